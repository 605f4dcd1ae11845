"""Superframes (thesis 4.1): each AV's object list at a `superframe` schedule instant, UPER-encoded."""

from typing import Protocol

import numpy as np

from desim.messages import Superframe
from desim.net.batches import Outgoing
from desim.net.codec import Codec
from desim.net.devices import DeviceTable
from desim.net.frames import Message
from desim.net.senders.numbering import Numbering
from desim.world import World


class ObjectSource(Protocol):
    """What a superframe is made of: desim.perception.pipeline.Perception (tracks) or the oracle."""

    def superframe(self, row: int, t_s: float) -> Superframe: ...


class SuperframeSender:
    """Schedule handler: one superframe per due AV, handed to `out` (the router) with its object list."""

    def __init__(
        self,
        *,
        world: World,
        devices: DeviceTable,
        codec: Codec,
        numbering: Numbering,
        out,
        objects: ObjectSource,
    ):
        self.world, self.devices, self.codec, self.numbering = world, devices, codec, numbering
        self.out, self.objects = out, objects

    def on_schedule(self, now_s: float, rows: np.ndarray) -> None:
        for row in rows:
            vid = self.world.ids[row]
            sf = self.objects.superframe(int(row), now_s)
            message = Message(
                self.numbering.next_id(), "superframe", vid, now_s, self.codec.encode_superframe(sf)
            )
            self.out.put(Outgoing(message, self.devices.index[vid], int(row), sf))
