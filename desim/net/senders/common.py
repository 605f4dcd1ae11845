"""What the senders share: run-wide message ids and J2735 msgCnt per sender, and their collaborators."""

from dataclasses import dataclass

import numpy as np

from desim.messages.units import MSG_COUNT_MODULUS
from desim.net.codec import Codec
from desim.net.devices import DeviceTable
from desim.world import World


class Numbering:
    """Run-wide message ids (one per generation, shared by its copies) and msgCnt per sender name."""

    def __init__(self):
        self.next_ids = np.zeros(1, np.int64)
        """The next message id, a (1,) cell: a channel engine serving a plan of BSMs takes ids from it too
        (desim.net.senders.planned_bsm)."""
        self._count: dict[str, int] = {}

    def next_id(self) -> int:
        msg_id = int(self.next_ids[0])
        self.next_ids[0] = msg_id + 1
        return msg_id

    def peek_count(self, sender: str) -> int:
        """The DE_MsgCount `next_count(sender)` will give."""
        return (self._count.get(sender, -1) + 1) % MSG_COUNT_MODULUS

    def next_count(self, sender: str) -> int:
        """J2735 DE_MsgCount of the sender's next message, 0..127 (a simulated BSM's sender is its track)."""
        self._count[sender] = (self._count.get(sender, -1) + 1) % MSG_COUNT_MODULUS
        return self._count[sender]


@dataclass(frozen=True, slots=True)
class SenderKit:
    """What every sender uses: the World (positions), the devices, the codec, the run's numbering, and
    `out`, the element that takes each Outgoing (the router)."""

    world: World
    devices: DeviceTable
    codec: Codec
    numbering: Numbering
    out: object
