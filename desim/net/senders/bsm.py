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
    """Schedule handler: one encoded BSM per due vehicle, handed to `out` (the router)."""

    def __init__(self, kit: SenderKit, *, congestion: CongestionControl | None = None, simulated=None):
        """`simulated`: a SimulatedBsmSender, given the AVs that sent now."""
        self.kit = kit
        self.congestion, self.simulated = congestion, simulated

    def on_schedule(self, now_s: float, rows: np.ndarray) -> None:
        w = self.kit.world
        if self.congestion is not None:
            devices = np.array([self.kit.devices.index[w.ids[r]] for r in rows])
            xy = np.column_stack((w.x_m, w.y_m))
            rows = rows[self.congestion.admit(now_s, devices, xy[rows], xy)]
        ids = [w.ids[r] for r in rows]
        z_m = w.motion().at_rows(now_s, rows)  # positions at the generation instant, between SUMO steps
        fields = messages.bsm_fields(
            ids,
            x_m=z_m.real,
            y_m=z_m.imag,
            heading_rad=w.heading_rad[rows],
            speed_mps=w.speed_mps[rows],
            accel_mps2=w.accel_mps2[rows],
            length_m=w.length_m[rows],
            width_m=w.width_m[rows],
            t_s=now_s,
            msg_count=np.array([self.kit.numbering.next_count(v) for v in ids]),
            geo=self.kit.codec.geo,
        )
        payloads = messages.encode_bsms(fields)
        for i, vid in enumerate(ids):
            message = Message(self.kit.numbering.next_id(), "bsm", vid, now_s, payloads[i])
            self.kit.out.put(Outgoing(message, self.kit.devices.index[vid], int(rows[i])))
        if self.simulated is not None:
            self.simulated.on_schedule(now_s, rows[w.role[rows] == int(Role.AV)])
