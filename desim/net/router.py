"""The split-level router (thesis 6.1): which path each message class takes.

Policies: "dsrc"; "cellular"; "both" (the same message on both paths, redundancy); "split"
(a low-resolution copy with the `split_low_res_objects` nearest objects over DSRC, the full
message over cellular: the receiver acts on the first and corrects on the second; for BSMs, which
have nothing to reduce, split = both). A sender inside a DSRC dead zone sends its DSRC copies over
cellular instead when dead_zone_fallback is on.
"""

import dataclasses

import numpy as np

from desim import messages
from desim.config import RouterSection
from desim.net.batches import CellularSend, DsrcSend, Outgoing
from desim.net.codec import Codec
from desim.net.zones import Zones
from desim.world import World


class Router:
    """put(Outgoing): hands the message to the DSRC path and/or the cellular path by its class's policy."""

    def __init__(
        self,
        cfg: RouterSection,
        *,
        world: World,
        codec: Codec,
        dsrc,
        cellular,
        holes: Zones,
        dead_zones: Zones,
    ):
        self.cfg, self.world, self.codec = cfg, world, codec
        self.dsrc, self.cellular = dsrc, cellular
        """Elements with put(DsrcSend) and put(CellularSend)."""
        self.holes, self.dead_zones = holes, dead_zones
        self.policy = {"bsm": cfg.bsm, "superframe": cfg.superframe}

    def add_class(self, cls: str, policy: str) -> None:
        """Route an application's message class by `policy` ("dsrc", "cellular", "both"; desim.apps)."""
        self.policy[cls] = policy

    def put(self, item: Outgoing) -> None:
        message, row = item.message, item.row
        policy = self.policy[message.cls]
        dsrc = policy in ("dsrc", "both", "split")
        cellular = policy in ("cellular", "both", "split")
        if dsrc and self.cfg.dead_zone_fallback and self._in(self.dead_zones, row):
            dsrc, cellular = False, True
        if dsrc:
            if policy == "split" and item.superframe is not None:
                low = messages.low_resolution(item.superframe, self.cfg.split_low_res_objects)
                payload = self.codec.encode_superframe(low)
                message = dataclasses.replace(item.message, payload=payload, resolution="low")
            self.dsrc.put(DsrcSend(message, item.device))
        if cellular:
            w = self.world
            self.cellular.put(CellularSend(item.message, (w.x_m[row], w.y_m[row]), self._in(self.holes, row)))

    def _in(self, zones: Zones, row: int) -> bool:
        w = self.world
        return bool(zones) and bool(
            zones.contains(
                np.array([[w.x_m[row], w.y_m[row]]]), [w.lane_id[row]], w.lane_pos_m[row : row + 1]
            )[0]
        )
