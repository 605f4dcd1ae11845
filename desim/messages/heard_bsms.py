"""The latest BSM each receiver heard from each TemporaryID: a handler of delivered BSMs.

Used to place connected vehicles: simulated BSMs skip what real BSMs already report (thesis 6.2.2),
BSM labels tie tracks to connected vehicles (thesis 4.1).
"""

from collections.abc import Callable

from desim.messages.bsm import HeardBsm, heard


class HeardBsms:
    """Per receiver, TemporaryID -> HeardBsm of the latest decoded BSM it was handed."""

    def __init__(self, accepts: Callable[[str], bool], *, simulated: bool):
        self.accepts = accepts
        """Whether a receiver keeps what it hears (e.g. AVs only)."""
        self.simulated = simulated
        """Whether simulated BSMs count (they place vehicles too, by an AV's estimate)."""
        self.by_receiver: dict[str, dict[int, HeardBsm]] = {}

    def __call__(self, receiver_id: str, message, t_s: float) -> None:
        """Handler of an accepted delivery (desim.net.subscriptions): keep its decoded position."""
        d = message.decoded
        if d is None or "x_m" not in d or (message.simulated and not self.simulated):
            return
        if self.accepts(receiver_id):
            self.by_receiver.setdefault(receiver_id, {})[d["id"]] = heard(d)

    def of(self, receiver_id: str) -> dict[int, HeardBsm]:
        """What this receiver heard (empty if nothing)."""
        return self.by_receiver.get(receiver_id, {})
