"""The end of a DSRC frame: the medium's verdicts become records, and each accepted reception a delivery.

A reception the channel delivered is then decoded and stale-filtered (desim.net.delivery); an accepted
one adds the OBU -> host hand-over latency and goes on as a Delivered (to an RSU's relay or to the
subscribed applications). The tap records the transmission, every candidate reception and the hops
(access, airtime, propagation, host).
"""

import numpy as np

from desim.net.batches import Aired, Delivered, Hops, Receptions, Transmitted
from desim.net.devices import DeviceTable
from desim.net.frames import DELIVERED
from desim.recorder import Coded


class DsrcReception:
    """put(Aired): filter, time, record and pass on every reception of one ended frame."""

    def __init__(self, *, devices: DeviceTable, delivery, tap):
        self.devices, self.delivery, self.tap = devices, delivery, tap

    def put(self, aired: Aired) -> None:
        frame, message = aired.frame, aired.frame.message
        outcome = self.delivery.accept(message, aired.outcome, aired.candidates)
        delivered = np.flatnonzero(outcome == DELIVERED)
        host_s = self.delivery.host_latency_s(len(delivered))
        propagation_s = aired.arrival_s[delivered] - aired.t_end_s
        arrival_s = aired.arrival_s.copy()
        arrival_s[delivered] += host_s
        n_bytes = len(message.payload)
        ids = self.devices.ids
        relay = ids[frame.device] if self.devices.is_rsu[frame.device] else ""
        self.tap.put(
            Transmitted(
                message, "dsrc", aired.channel, aired.t_start_s, n_bytes, frame.mpdu_bytes, relay=relay
            )
        )
        receivers = Coded(aired.candidates, ids)  # device ids, looked up when the rows are written
        self.tap.put(
            Receptions(
                message,
                "dsrc",
                aired.channel,
                aired.t_start_s,
                receivers,
                outcome,
                arrival_s,
                n_bytes,
                frame.mpdu_bytes,
                aired.distance_m,
                aired.rx_power_dbm,
                aired.sinr_db,
                relay=relay,
            )
        )
        airtime_s = aired.t_end_s - aired.t_start_s
        self.tap.put(
            Hops(
                message,
                "dsrc",
                "",
                {"access": aired.t_start_s - frame.t_enqueue_s, "airtime": airtime_s},
                aired.channel,
                relay,
            )
        )
        if len(delivered):
            hops = {"propagation": propagation_s, "host": np.asarray(host_s, dtype=float)}
            delivered_to = Coded(aired.candidates[delivered], ids)
            self.tap.put(Hops(message, "dsrc", delivered_to, hops, aired.channel, relay))
        if self.delivery.wanted(message.cls):
            for i in delivered.tolist():
                device = int(aired.candidates[i])
                self.delivery.put(Delivered(message, ids[device], device, float(arrival_s[i])))
