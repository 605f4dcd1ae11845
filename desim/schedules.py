"""Periodic schedules: one SimPy process per schedule, serving all member vehicles at once.

A schedule fires every `period_s` at its priority. With per-vehicle phases (e.g. BSMs, so
that vehicles do not all transmit at the same instant) it wakes once per distinct phase in
the period and hands the handlers only the rows due then; phases are quantized to
`phase_resolution_s` (schedules.phase_resolution_s). A planner (`subscribe_plan`) is shown each plan
when it is made: every instant of the period still to come with its rows, while the World stays as it
is (a change of rows makes a new plan), so that a handler can do the work of the whole period at once.
An `executor` may then serve a plan's instants itself, without an event per instant (the BSMs:
desim.net.senders.planned_bsm), as the schedule would, or decline.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import simpy

from desim.kernel.env import Kernel, Priority, quantize_s
from desim.roles import Role
from desim.world import World

PHASE_RESOLUTION_S = 1e-6
"""Default phase grid (schedules.phase_resolution_s): the kernel's microsecond."""
Handler = Callable[[float, np.ndarray], None]
Plan = list[tuple[float, np.ndarray]]
"""(instant s, World rows due then), by instant."""
Planner = Callable[[Plan], None]
Executor = Callable[[float, Plan, bool], simpy.Event | None]
"""(period start s, plan by phase, whether its first instant is still to be waited for) -> an event whose
value is how many instants it served, or None (it does not serve this plan)."""


class PeriodicSchedule:
    """Calls `handler(now_s, rows)` for the World rows in `members` that are due.

    `members(world)` returns a boolean mask over rows (e.g. AVs only). With `phased=True`
    each vehicle gets a phase in [0, period) drawn at departure from the stream
    "phase.<name>/<vehicle id>", kept in the World column "phase.<name>".
    """

    def __init__(
        self,
        kernel: Kernel,
        world: World,
        name: str,
        period_s: float,
        priority: Priority,
        members: Callable[[World], np.ndarray],
        *,
        phased: bool = False,
        phase_resolution_s: float = PHASE_RESOLUTION_S,
    ):
        if period_s <= 0:
            raise ValueError(f"schedule {name}: period_s must be > 0")
        self.kernel, self.world, self.name = kernel, world, name
        self.period_s, self.priority, self.members, self.phased = period_s, priority, members, phased
        self.phase_resolution_s = phase_resolution_s
        self.column = f"phase.{name}"
        self.handlers: list[Handler] = []
        self.planners: list[Planner] = []
        self.executor: Executor | None = None
        """Serves plans in the handlers' stead where it can (module docstring)."""
        if phased:
            world.add_static_column(self.column, np.float64, 0.0)
        self._process = None

    def subscribe(self, handler: Handler) -> None:
        """Add a handler; the schedule's process starts with the first one."""
        self.handlers.append(handler)
        if self._process is None:
            self._process = self.kernel.process(self._run())

    def subscribe_plan(self, planner: Planner) -> None:
        """Show `planner` every plan before its first instant is served (handlers still serve each)."""
        self.planners.append(planner)

    def draw_phase_s(self, vehicle_id: str) -> float:
        """Phase of one vehicle in [0, period), quantized to phase_resolution_s."""
        slots = max(int(round(self.period_s / self.phase_resolution_s)), 1)
        slot = self.kernel.rng.fresh(f"{self.column}/{vehicle_id}").integers(slots)
        return float(slot * self.phase_resolution_s)

    def _phases(self) -> np.ndarray:
        return self.world.column(self.column) if self.phased else np.zeros(self.world.n)

    def _run(self):
        k = math.ceil(self.kernel.now / self.period_s - 1e-9)  # first period boundary not in the past
        while True:
            t0_s = k * self.period_s
            yield self.kernel.at(t0_s, self.priority, self.name)
            done_phase_s = -1.0
            while True:  # one plan per period, made again when the World's rows change
                plan, version = self._plan(done_phase_s, self.kernel.now - t0_s), self.world.version
                if self.planners:
                    instants = [
                        (max(quantize_s(t0_s + phase_s), self.kernel.now), rows) for phase_s, rows in plan
                    ]
                    for planner in self.planners:
                        planner(instants)
                start, woken = 0, False
                done = self._executed(t0_s, plan)
                if done is not None:
                    start = yield done
                    if start:
                        done_phase_s = plan[start - 1][0]
                    if start == len(plan):
                        break
                    woken = True  # instant `start` came (its wait is over) but was not served
                for phase_s, rows in plan[start:]:
                    if not woken and phase_s > 0.0 and self.kernel.now < t0_s + phase_s:
                        yield self.kernel.at(t0_s + phase_s, self.priority, self.name)
                    woken = False
                    if self.world.version != version:
                        break  # rows moved while waiting: plan again from here (this phase not served)
                    for handler in self.handlers:
                        handler(self.kernel.now, rows)
                    done_phase_s = phase_s
                else:
                    break
            k += 1

    def _executed(self, t0_s: float, plan: Plan) -> simpy.Event | None:
        """The executor's event for the plan (None: no executor, no plan, or it declined)."""
        if self.executor is None or not plan:
            return None
        phase_s = plan[0][0]
        return self.executor(t0_s, plan, phase_s > 0.0 and self.kernel.now < t0_s + phase_s)

    def _plan(self, after_phase_s: float, elapsed_s: float) -> list[tuple[float, np.ndarray]]:
        """(phase, rows due then) of the member rows with a phase after `after_phase_s` and not already
        past in the period (`elapsed_s` into it: a vehicle that departs after its phase waits for the next
        period), by phase."""
        phases = self._phases()
        due = (phases > after_phase_s) & (phases >= elapsed_s - 1e-9)
        rows = np.flatnonzero(self.members(self.world) & due)
        if not len(rows):
            return []
        rows = rows[np.argsort(phases[rows], kind="stable")]
        ordered = phases[rows]
        starts = np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1]]).tolist()
        ends = [*starts[1:], len(rows)]
        return [(float(ordered[a]), rows[a:b]) for a, b in zip(starts, ends, strict=True)]


@dataclass(frozen=True)
class Schedules:
    """The run's periodic schedules (thesis 4.1); each one's process starts at its first subscriber."""

    sensing: PeriodicSchedule
    """LIDAR frames of every AV (schedules.sensing_hz)."""
    bsm: PeriodicSchedule
    """BSM instants of every connected vehicle, AVs included (schedules.bsm_hz, phased per vehicle)."""
    superframe: PeriodicSchedule
    """Superframe instants of every AV (schedules.superframe_hz, phased per AV when superframe_phase =
    "random")."""

    def phase_columns(self, vehicle_id: str) -> dict[str, float]:
        """Static World columns of a departing vehicle: its phase in every phased schedule."""
        return {
            s.column: s.draw_phase_s(vehicle_id)
            for s in (self.sensing, self.bsm, self.superframe)
            if s.phased
        }


def standard_schedules(kernel: Kernel, world: World, config) -> Schedules:
    """LIDAR frames and superframes for AVs, BSMs for every connected vehicle (AVs included), each sender
    with its own phase when bsm_phase / superframe_phase = "random" (`Schedules.phase_columns` draws it)."""

    def avs(w: World) -> np.ndarray:
        return w.rows_with_role(Role.AV)

    def connected(w: World) -> np.ndarray:
        return w.rows_with_role(Role.AV, Role.CONNECTED)

    def sending(name: str, hz: float, members, phase: str) -> PeriodicSchedule:
        return PeriodicSchedule(
            kernel,
            world,
            name,
            1.0 / hz,
            Priority.SEND,
            members,
            phased=phase == "random",
            phase_resolution_s=config.phase_resolution_s,
        )

    return Schedules(
        sensing=PeriodicSchedule(kernel, world, "sensing", 1.0 / config.sensing_hz, Priority.SENSE, avs),
        bsm=sending("bsm", config.bsm_hz, connected, config.bsm_phase),
        superframe=sending("superframe", config.superframe_hz, avs, config.superframe_phase),
    )
