"""Message numbers shared by every sender of a run: run-wide message ids and J2735 msgCnt per sender."""

import itertools

from desim.messages.units import MSG_COUNT_MODULUS


class Numbering:
    """Run-wide message ids (one per generation, shared by its copies) and msgCnt per sender name."""

    def __init__(self):
        self._ids = itertools.count()
        self._count: dict[str, int] = {}

    def next_id(self) -> int:
        return next(self._ids)

    def next_count(self, sender: str) -> int:
        """J2735 DE_MsgCount of the sender's next message, 0..127 (a simulated BSM's sender is its track)."""
        self._count[sender] = (self._count.get(sender, -1) + 1) % MSG_COUNT_MODULUS
        return self._count[sender]
