"""The cellular path of the radio: up to the cloud, down to every vehicle of the message's class within
`relevance_radius_m` of its origin (geocast), each arrival an event; a receiver in a coverage hole (or
gone) when the message arrives gets nothing (dead_zone). Accepted arrivals add the OBU -> host latency.
"""

import numpy as np

from desim.config import CellularSection
from desim.kernel.env import Priority
from desim.net.batches import CellularSend, Delivered, Hops, Receptions, Transmitted
from desim.net.cellular import CellularHops
from desim.net.devices import DeviceTable
from desim.net.frames import DEAD_ZONE, DELIVERED, Message
from desim.net.zones import Zones
from desim.roles import Role
from desim.world import World

RECEIVER_ROLES = {"superframe": (Role.AV,), "bsm": (Role.AV, Role.CONNECTED)}
"""Superframes go to AVs (they fuse them), BSMs to every connected vehicle."""


class CellularPath:
    """put(CellularSend): geocast one message through the cloud; records every fate through `tap`."""

    def __init__(
        self,
        cfg: CellularSection,
        *,
        kernel,
        world: World,
        devices: DeviceTable,
        hops: CellularHops,
        holes: Zones,
        delivery,
        tap,
    ):
        self.cfg, self.kernel, self.world, self.devices = cfg, kernel, world, devices
        self.hops, self.holes, self.delivery, self.tap = hops, holes, delivery, tap
        self.receiver_roles = dict(RECEIVER_ROLES)

    def add_class(self, cls: str, roles: tuple[Role, ...]) -> None:
        """Geocast an application's message class to the vehicles of `roles` (desim.apps)."""
        self.receiver_roles[cls] = roles

    def put(self, item: CellularSend) -> None:
        message, w = item.message, self.world
        near = (
            np.hypot(w.x_m - item.origin_xy_m[0], w.y_m - item.origin_xy_m[1]) <= self.cfg.relevance_radius_m
        )
        rows = np.flatnonzero(w.rows_with_role(*self.receiver_roles[message.cls]) & near)
        receivers = [w.ids[r] for r in rows if w.ids[r] != message.sender_id]
        n_bytes, now = len(message.payload), self.kernel.now
        outcome = "dead_zone" if item.sender_in_hole else "sent"
        self.tap.put(Transmitted(message, "cellular", 0, now, n_bytes, n_bytes, outcome))
        fates = self.hops.draw(
            now, n_bytes, len(receivers), sender_in_hole=item.sender_in_hole, uplink=item.uplink
        )
        for i in np.flatnonzero(fates.outcome == DELIVERED):
            receiver, t_s = receivers[i], float(fates.arrival_s[i])
            hops = {**fates.hops, "downlink": float(fates.downlink_s[i])}
            self.kernel.call_at(
                t_s, Priority.DELIVER, "cell.deliver", self._arrive, message, receiver, t_s, hops
            )
        failed = np.flatnonzero(fates.outcome != DELIVERED)
        if failed.size:
            self.tap.put(
                Receptions(
                    message,
                    "cellular",
                    0,
                    now,
                    [receivers[i] for i in failed],
                    fates.outcome[failed],
                    fates.arrival_s[failed],
                    n_bytes,
                    n_bytes,
                )
            )

    def _arrive(self, message: Message, receiver_id: str, t_s: float, hops: dict) -> None:
        w = self.world
        row, device = w.index.get(receiver_id), self.devices.index.get(receiver_id)
        outcome = np.array([DELIVERED], dtype=np.int8)
        if row is None or device is None or not self.devices.present[device]:
            outcome[0] = DEAD_ZONE  # the receiver has left the network
        elif (
            self.holes
            and self.holes.contains(
                w.position_at(t_s, np.array([row])), [w.lane_id[row]], w.lane_pos_m[row : row + 1]
            )[0]
        ):
            outcome[0] = DEAD_ZONE
        else:
            outcome = self.delivery.accept(message, outcome, np.array([device]))
        delivered = outcome[0] == DELIVERED
        host_s = float(self.delivery.host_latency_s(1)[0]) if delivered else 0.0
        n_bytes = len(message.payload)
        start_s = t_s - sum(hops.values())
        self.tap.put(
            Receptions(
                message,
                "cellular",
                0,
                start_s,
                [receiver_id],
                outcome,
                np.array([t_s + host_s]),
                n_bytes,
                n_bytes,
            )
        )
        if delivered:
            self.tap.put(Hops(message, "cellular", receiver_id, {**hops, "host": host_s}))
            self.delivery.put(Delivered(message, receiver_id, device, t_s + host_s))
