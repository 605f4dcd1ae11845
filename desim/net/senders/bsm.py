"""BSM Part 1 (SAE J2735 BSMcoreData) of every connected vehicle and AV due at a `bsm` schedule instant.

With SAE J2945/1 congestion control a vehicle sends only when its density-based inter-transmit time
has passed (desim.net.congestion). The AVs among the senders then send their simulated BSMs, if the
run has them (thesis 6.2.2).
"""

import numpy as np

from desim import messages
from desim.net.batches import Outgoing
from desim.net.congestion import CongestionControl
from desim.net.frames import Message
from desim.net.senders.common import SenderKit
from desim.roles import Role


class BsmSender:
    """Schedule handler: one encoded BSM per due vehicle, handed to `out` (the router).

    As a planner (`on_plan`) it encodes the BSMs of a whole plan at once, each at its own instant and
    with the message count its vehicle will have then; `on_schedule` sends those it finds for its rows
    and instant, and encodes the others itself (the same bytes either way)."""

    def __init__(self, kit: SenderKit, *, congestion: CongestionControl | None = None, simulated=None):
        """`simulated`: a SimulatedBsmSender, given the AVs that sent now."""
        self.kit = kit
        self.congestion, self.simulated = congestion, simulated
        self._planned: dict[int, tuple[float, int, bytes]] = {}
        """World row -> (instant s, message count, payload) of the current plan."""
        self._planned_at_s = -1.0
        """The World's time (its last SUMO step) the plan's positions were extrapolated from."""

    def on_plan(self, plan: list[tuple[float, np.ndarray]]) -> None:
        """Encode the BSM of every row of a schedule plan ((instant s, rows) while the World stays)."""
        w, numbering = self.kit.world, self.kit.numbering
        self._planned_at_s = w.t_s
        if not plan:
            self._planned = {}
            return
        rows = np.concatenate([r for _, r in plan])
        t_s = np.repeat([t for t, _ in plan], [len(r) for _, r in plan])
        z_m = w.motion().at_each(t_s, rows)
        ids = [w.ids[r] for r in rows.tolist()]
        counts = [numbering.peek_count(v) for v in ids]
        payloads = self._encode(ids, rows, z_m, t_s, np.array(counts))
        self._planned = dict(
            zip(rows.tolist(), zip(t_s.tolist(), counts, payloads, strict=True), strict=True)
        )

    def _encode(self, ids: list[str], rows: np.ndarray, z_m: np.ndarray, t_s, counts) -> list[bytes]:
        w = self.kit.world
        fields = messages.bsm_fields(
            ids,
            x_m=z_m.real,
            y_m=z_m.imag,
            heading_rad=w.heading_rad[rows],
            speed_mps=w.speed_mps[rows],
            accel_mps2=w.accel_mps2[rows],
            length_m=w.length_m[rows],
            width_m=w.width_m[rows],
            t_s=t_s,
            msg_count=counts,
            geo=self.kit.codec.geo,
        )
        return messages.encode_bsms(fields)

    def on_schedule(self, now_s: float, rows: np.ndarray) -> None:
        w, numbering = self.kit.world, self.kit.numbering
        if self.congestion is not None:
            devices = np.array([self.kit.devices.index[w.ids[r]] for r in rows])
            xy = np.column_stack((w.x_m, w.y_m))
            rows = rows[self.congestion.admit(now_s, devices, xy[rows], xy)]
        row_list = rows.tolist()
        ids = [w.ids[r] for r in row_list]
        counts = [numbering.next_count(v) for v in ids]
        payloads = [self._planned_payload(r, now_s, c) for r, c in zip(row_list, counts, strict=True)]
        if None in payloads:  # not (or differently) planned, or SUMO stepped since the plan: encode here
            z_m = w.motion().at_rows(now_s, rows)  # positions at the generation instant, between SUMO steps
            payloads = self._encode(ids, rows, z_m, now_s, np.array(counts))
        out, index = self.kit.out, self.kit.devices.index
        for vid, row, payload in zip(ids, row_list, payloads, strict=True):
            out.put(Outgoing(Message(numbering.next_id(), "bsm", vid, now_s, payload), index[vid], row))
        if self.simulated is not None:
            self.simulated.on_schedule(now_s, rows[w.role[rows] == int(Role.AV)])

    def planned_now(self) -> bool:
        """Whether the current plan was made at the World's current step (its positions hold)."""
        return self.kit.world.t_s == self._planned_at_s

    def planned(self, row: int) -> bytes:
        """The payload the current plan encoded for the row."""
        return self._planned[row][2]

    def _planned_payload(self, row: int, now_s: float, count: int) -> bytes | None:
        planned = self._planned.get(row)
        stale = self.kit.world.t_s != self._planned_at_s  # a SUMO step since: positions have moved on
        if stale or planned is None or abs(planned[0] - now_s) > 0.5e-6 or planned[1] != count:
            return None
        return planned[2]
