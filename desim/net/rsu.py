"""Roadside units: what an RSU receives it rebroadcasts on DSRC once (RSU -> OBU, after relay_latency)
and/or forwards over its wired backhaul to the cloud, which sends it down to the vehicles near the RSU."""

from desim.kernel.env import Priority
from desim.net.batches import CellularSend, Delivered, DsrcSend


class RsuRelay:
    """put(Delivered) of a message received by an RSU: relay it once per (RSU, message, resolution)."""

    def __init__(self, *, kernel, rsus: dict[int, tuple], rng):
        """`rsus`: device index -> (its RsuSection, relay latency model, backhaul latency model)."""
        self.kernel, self.rsus, self.rng = kernel, rsus, rng
        self.dsrc = self.cellular = None
        self._relayed: set[tuple[int, int, str]] = set()

    @property
    def has_rsus(self) -> bool:
        return bool(self.rsus)

    def connect(self, *, dsrc, cellular) -> None:
        """The paths it sends on (built after it: they deliver to it, it sends on them)."""
        self.dsrc, self.cellular = dsrc, cellular

    def put(self, item: Delivered) -> None:
        message, device = item.message, item.device
        key = (device, message.msg_id, message.resolution)
        if key in self._relayed:
            return
        self._relayed.add(key)
        rsu, relay_latency, backhaul = self.rsus[device]
        if rsu.rebroadcast:
            delay_s = float(relay_latency.sample_s(1, self.rng)[0])
            self.kernel.at(self.kernel.now + delay_s, Priority.SEND, "rsu.relay").callbacks.append(
                lambda _e: self.dsrc.put(DsrcSend(message, device))
            )
        if rsu.to_cloud:
            self.cellular.put(CellularSend(message, (rsu.x_m, rsu.y_m), False, uplink=backhaul))
