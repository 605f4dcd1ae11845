"""Roadside units: what an RSU receives it rebroadcasts on DSRC once (RSU -> OBU, after relay_latency)
and/or forwards over its wired backhaul to the cloud, which sends it down to the vehicles near the RSU."""

from desim.kernel.env import Priority
from desim.net.batches import CellularSend, Delivered, DsrcSend

KEEP_RELAYED_S = 10.0
"""A relayed message is remembered this long after its generation: a later copy of it is stale anyway
(the stale filter keeps the newest generation) and no path delays a copy that long (our choice)."""


class RsuRelay:
    """put(Delivered) of a message received by an RSU: relay it once per (RSU, message, resolution)."""

    def __init__(self, *, kernel, rsus: dict[int, tuple], rng):
        """`rsus`: device index -> (its RsuSection, relay latency model, backhaul latency model)."""
        self.kernel, self.rsus, self.rng = kernel, rsus, rng
        self.dsrc = self.cellular = None
        self._relayed: dict[tuple[int, int, str], float] = {}
        """(device, msg_id, resolution) -> generation time, s, of what was relayed; pruned (prune())."""
        self._pruned_at_s = 0.0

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
        self._relayed[key] = message.t_gen_s
        self._prune(item.t_s)
        rsu, relay_latency, backhaul = self.rsus[device]
        if rsu.rebroadcast:
            delay_s = float(relay_latency.sample_s(1, self.rng)[0])
            self.kernel.at(self.kernel.now + delay_s, Priority.SEND, "rsu.relay").callbacks.append(
                lambda _e: self.dsrc.put(DsrcSend(message, device))
            )
        if rsu.to_cloud:
            self.cellular.put(CellularSend(message, (rsu.x_m, rsu.y_m), False, uplink=backhaul))

    def _prune(self, now_s: float) -> None:
        """Forget relayed messages generated more than KEEP_RELAYED_S ago (at most once per second)."""
        if now_s - self._pruned_at_s < 1.0:
            return
        self._pruned_at_s = now_s
        old = now_s - KEEP_RELAYED_S
        self._relayed = {k: t for k, t in self._relayed.items() if t >= old}
