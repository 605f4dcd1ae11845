"""The latest BSM each receiver heard from each TemporaryID: a handler of delivered BSMs.

Used to place connected vehicles: simulated BSMs skip what real BSMs already report (thesis 6.2.2),
BSM labels tie tracks to connected vehicles (thesis 4.1). Both read only BSMs at most 0.3 s old
(desim.perception.pipeline.BSM_MAX_AGE_S, desim.net.senders.simulated_bsm.SIMULATED_BSM_HEARD_S), so
entries older than KEEP_S are dropped once per KEEP_S of simulated time: memory stays bounded by the
vehicles heard recently, not every TemporaryID of the run.
"""

from collections.abc import Callable

from desim.messages.bsm import HeardBsm, heard

KEEP_S = 1.0
"""How long a heard BSM is kept (our choice: over three times the freshest use, 0.3 s)."""


class HeardBsms:
    """Per receiver, TemporaryID -> HeardBsm of the latest decoded BSM it was handed."""

    def __init__(self, accepts: Callable[[str], bool], *, simulated: bool):
        self.accepts = accepts
        """Whether a receiver keeps what it hears (e.g. AVs only)."""
        self.simulated = simulated
        """Whether simulated BSMs count (they place vehicles too, by an AV's estimate)."""
        self.by_receiver: dict[str, dict[int, HeardBsm]] = {}
        self._pruned_s = 0.0

    def __call__(self, receiver_id: str, message, t_s: float) -> None:
        """Handler of an accepted delivery (desim.net.subscriptions): keep its decoded position."""
        d = message.decoded
        if d is None or "x_m" not in d or (message.simulated and not self.simulated):
            return
        if self.accepts(receiver_id):
            self.by_receiver.setdefault(receiver_id, {})[d["id"]] = heard(d)
        if t_s - self._pruned_s >= KEEP_S:
            self._prune(t_s)

    def _prune(self, t_s: float) -> None:
        """Drop what was heard more than KEEP_S before t_s, and receivers left with nothing."""
        oldest_s = t_s - KEEP_S
        for receiver_id, held in list(self.by_receiver.items()):
            kept = {k: v for k, v in held.items() if v.t_s >= oldest_s}
            if kept:
                self.by_receiver[receiver_id] = kept
            else:
                del self.by_receiver[receiver_id]
        self._pruned_s = t_s

    def of(self, receiver_id: str) -> dict[int, HeardBsm]:
        """What this receiver heard (empty if nothing)."""
        return self.by_receiver.get(receiver_id, {})
