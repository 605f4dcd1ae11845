"""The BSM schedule's plans served in the control channel's engine: no SimPy event or Python per BSM.

Each vehicle sends at its own phase, so the BSM schedule wakes once per vehicle, and each BSM took a SimPy
event, a Message, the router's and the DSRC path's calls and a Frame (~15 us of Python; ~16 % of the
200-vehicle ns-3-like road). Where nothing but that is asked of a BSM (the default), a plan's BSMs, already
encoded by the BSM sender's planner, go to the control channel's engine (desim.net.engine.ChannelEngine.plan)
with their instants: each instant is an engine event with the eid the schedule's wait would take, its BSMs
take the next message ids and are enqueued in row order as the schedule's handler would, and the frames
are built only when their journal is read. Results are identical (tests/integration/test_planned_bsms.py).

Served so when: the schedule has the BSM sender alone (no congestion control, no simulated BSMs, no other
handler or planner), BSMs go over DSRC only (router policy "dsrc", no dead-zone fallback) on a channel an
engine serves, and no part receives them (quiet). Otherwise, or from an instant reached after the World
changed, the schedule's own per-instant path serves them.
"""

import numpy as np
import simpy

from desim.net import engine_core
from desim.net.engine import ChannelEngine, PlannedFrame


class PlannedBsms:
    """The BSM schedule's executor (desim.schedules.PeriodicSchedule.executor): serves a plan's instants
    in the engine, or declines (None)."""

    def __init__(self, *, kernel, schedule, sender, router, dsrc):
        """`schedule`: the BSM PeriodicSchedule; `sender`: its BsmSender (whose `on_plan` encoded the plan);
        `router`, `dsrc`: the Router and the DsrcPath the sender's BSMs go through."""
        self.kernel, self.schedule, self.sender = kernel, schedule, sender
        self.router, self.dsrc = router, dsrc
        self._vehicles: list[str] = []
        self._first = np.zeros(1, np.int64)
        self._counted = 0
        self._done: simpy.Event | None = None

    def engine(self) -> ChannelEngine | None:
        """The engine of the BSMs' channel, if it may serve them now (module docstring)."""
        sender, router, schedule = self.sender, self.router, self.schedule
        mac = self.dsrc.macs.get(self.dsrc.class_channel["bsm"])
        if not (
            isinstance(mac, ChannelEngine)
            and mac._quiet is not None
            and mac._quiet("bsm")
            and sender.congestion is None
            and sender.simulated is None
            and schedule.handlers == [sender.on_schedule]
            and schedule.planners == [sender.on_plan]
            and router.policy["bsm"] == "dsrc"
            and not (router.cfg.dead_zone_fallback and router.dead_zones)
            and sender.planned_now()
        ):
            return None
        return mac

    def __call__(self, t0_s: float, plan: list[tuple[float, np.ndarray]], wait_first: bool):
        """Serve the plan's instants (phase s after t0_s, World rows) from its first (at once unless
        `wait_first`); returns an event whose value is the number of instants served (all, or those before
        one reached after the World changed: the schedule serves that one and the rest itself), or None."""
        engine = self.engine()
        if engine is None:
            return None
        w, kit, planned = self.sender.kit.world, self.sender.kit, self.sender.planned
        index, ac = kit.devices.index, self.dsrc.ac["bsm"]
        bsms, vehicles, first = [], [], [0]
        for _, rows in plan:
            for row in rows.tolist():
                vid, payload = w.ids[row], planned(row)
                bsms.append(
                    PlannedFrame(vid, index[vid], payload, self.dsrc.mpdu_bytes("bsm", len(payload)), ac)
                )
                vehicles.append(vid)
            first.append(len(bsms))
        self._vehicles, self._first, self._counted = vehicles, np.array(first, np.int64), 0
        self._done = done = simpy.Event(self.kernel)
        times_s = np.array([t0_s + phase_s for phase_s, _ in plan])
        engine.plan(bsms, self._first, times_s, kit.numbering.next_ids, not wait_first, self._returned)
        return done

    def _returned(self, code: int, j: int) -> None:
        """The engine served instant j, the last (PLAN_RETURN), or reached it after the World changed
        (PLAN_STOP): the served vehicles' message counts move on, and the schedule resumes."""
        served = j + 1 if code == engine_core.PLAN_RETURN else j
        numbering = self.sender.kit.numbering
        for vid in self._vehicles[self._first[self._counted] : self._first[served]]:
            numbering.next_count(vid)
        self._counted = served
        self._done.succeed(served)
