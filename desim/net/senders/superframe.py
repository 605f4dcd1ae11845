"""Superframes (thesis 4.1): each AV's object list at a `superframe` schedule instant, UPER-encoded."""

from typing import Protocol

import numpy as np

from desim.messages import Superframe
from desim.net.batches import Outgoing
from desim.net.frames import Message
from desim.net.senders.common import SenderKit


class ObjectSource(Protocol):
    """What a superframe is made of: desim.perception.pipeline.Perception (tracks) or the oracle."""

    def superframe(self, row: int, t_s: float) -> Superframe: ...


class SuperframeSender:
    """Schedule handler: one superframe per due AV, handed to `out` (the router) with its object list."""

    def __init__(self, kit: SenderKit, *, objects: ObjectSource):
        self.kit = kit
        self.objects = objects

    def on_schedule(self, now_s: float, rows: np.ndarray) -> None:
        for row in rows:
            vid = self.kit.world.ids[row]
            sf = self.objects.superframe(int(row), now_s)
            message = Message(
                self.kit.numbering.next_id(), "superframe", vid, now_s, self.kit.codec.encode_superframe(sf)
            )
            self.kit.out.put(Outgoing(message, self.kit.devices.index[vid], int(row), sf))
