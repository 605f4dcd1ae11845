"""The end of a DSRC frame: the medium's verdicts become records, and each accepted reception a delivery.

A reception the channel delivered is then decoded and stale-filtered (desim.net.delivery); an accepted
one adds the OBU -> host hand-over latency and goes on as a Delivered (to an RSU's relay or to the
subscribed applications). The tap gets one DsrcFrame per frame: the transmission, every candidate
reception and the hops (access, airtime, propagation, host).
"""

import numpy as np

from desim.net.batches import Aired, Delivered, DsrcFrame
from desim.net.devices import DeviceTable
from desim.net.frames import DELIVERED


class DsrcReception:
    """put(Aired): filter, time, record and pass on every reception of one ended frame."""

    def __init__(self, *, devices: DeviceTable, delivery, tap):
        self.devices, self.delivery, self.tap = devices, delivery, tap

    def put(self, aired: Aired) -> None:
        frame, message = aired.frame, aired.frame.message
        outcome = self.delivery.accept(message, aired.outcome, aired.candidates)
        delivered = (outcome == DELIVERED).nonzero()[0]
        host_s = np.asarray(self.delivery.host_latency_s(len(delivered)), dtype=float)
        ids = self.devices.ids
        relay = ids[frame.device] if self.devices.is_rsu[frame.device] else ""
        self.tap.put(DsrcFrame(aired, outcome, delivered, host_s, ids, relay))
        if len(delivered) and self.delivery.wanted(message.cls):
            arrival_s = aired.arrival_s[delivered] + host_s
            for device, t_s in zip(aired.candidates[delivered].tolist(), arrival_s.tolist(), strict=True):
                self.delivery.put(Delivered(message, ids[device], device, t_s))
