"""The split-level router (thesis 6.1): path per message class, dead-zone fallback, stale filter.

Policies: "dsrc"; "cellular"; "both" (the same message on both paths, redundancy); "split"
(a low-resolution copy over DSRC, the full message over cellular: the receiver acts on the
first and corrects on the second; for BSMs, which have nothing to reduce, split = both).
A sender inside a DSRC dead zone sends its DSRC copies over cellular instead when
dead_zone_fallback is on. At each receiver a copy is accepted only if it is newer than the last
accepted message of that sender and class (for a simulated BSM: of the vehicle it reports), or is
the full-resolution correction of the low-resolution copy of the same generation (6.1.1: stale
messages dropped by timestamp).
"""

import numpy as np

from desim.net.frames import DECODE_ERROR, DELIVERED, STALE, Message

RESOLUTION_CODE = {"low": 1, "full": 2}


class StaleFilter:
    """Last accepted generation time and resolution per (sender, receiver) device pair, per class;
    simulated BSMs per (receiver, tracked vehicle they report), as an AV sends several at once."""

    def __init__(self):
        self._t_gen: dict[str, np.ndarray] = {}  # class -> [sender, receiver]
        self._res: dict[str, np.ndarray] = {}
        self._keyed: dict[str, dict[int, tuple[float, int]]] = {}

    def _grow(self, cls: str, n: int) -> None:
        t, r = self._t_gen.get(cls), self._res.get(cls)
        if t is None or len(t) < n:
            size = max(n, 2 * (0 if t is None else len(t)), 16)
            new_t, new_r = np.full((size, size), -np.inf), np.zeros((size, size), dtype=np.int8)
            if t is not None:
                new_t[: len(t), : len(t)], new_r[: len(r), : len(r)] = t, r
            self._t_gen[cls], self._res[cls] = new_t, new_r

    def accept(
        self, cls: str, sender: int, receivers: np.ndarray, t_gen_s: float, resolution: str
    ) -> np.ndarray:
        """Boolean per receiver: accepted (and remembered) or stale."""
        self._grow(cls, max(sender, int(receivers.max(initial=0))) + 1)
        sender_t, sender_r = self._t_gen[cls][sender], self._res[cls][sender]  # views of the sender's row
        last_t, last_r = sender_t[receivers], sender_r[receivers]
        code = RESOLUTION_CODE[resolution]
        ok = (t_gen_s > last_t) | ((t_gen_s == last_t) & (code > last_r))
        accepted = receivers[ok]
        sender_t[accepted] = t_gen_s
        sender_r[accepted] = code
        return ok

    def accept_keyed(self, key: str, receivers: np.ndarray, t_gen_s: float, resolution: str) -> np.ndarray:
        """`accept` for a sender named by a key (a simulated BSM's tracked vehicle)."""
        last = self._keyed.setdefault(key, {})
        code = RESOLUTION_CODE[resolution]
        ok = np.zeros(len(receivers), dtype=bool)
        for i, receiver in enumerate(receivers.tolist()):
            t, r = last.get(receiver, (-np.inf, 0))
            if t_gen_s > t or (t_gen_s == t and code > r):
                ok[i] = True
                last[receiver] = (t_gen_s, code)
        return ok


def decode_once(message: Message, decoder) -> bool:
    """Decode a message's payload the first time it is delivered; False if it is malformed."""
    if message.decoded is None and not message.decode_failed:
        try:
            message.decoded = decoder(message.payload)
        except ValueError:  # desim.messages.DecodeError
            message.decode_failed = True
    return not message.decode_failed


def filter_delivered(
    outcome: np.ndarray,
    message: Message,
    decoder,
    stale: StaleFilter,
    sender: int,
    receivers: np.ndarray,
    decode: bool = True,
) -> np.ndarray:
    """Turn delivered receptions into decode_error or stale where they are; returns the new outcomes.

    The payload is decoded (once per message) when `decode` is set, i.e. when an application
    subscribes to the class: a message nobody reads is not decoded.
    """
    delivered = outcome == DELIVERED
    if not delivered.any():
        return outcome
    outcome = outcome.copy()
    if decode and not decode_once(message, decoder):
        outcome[delivered] = DECODE_ERROR
        return outcome
    idx = np.flatnonzero(delivered)
    if message.simulated:
        ok = stale.accept_keyed(message.simulated_for, receivers[idx], message.t_gen_s, message.resolution)
    else:
        ok = stale.accept(message.cls, sender, receivers[idx], message.t_gen_s, message.resolution)
    outcome[idx[~ok]] = STALE
    return outcome
