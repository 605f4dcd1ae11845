"""Which per-receiver rows the recording tap writes (config output.receptions).

    all     every candidate reception (`messages` event "rx") and every per-receiver hop (`latency`
            rows with a receiver)
    sample  the same rows, but only of the transmissions whose msg_id is sampled: 1 in N messages,
            chosen by a hash of msg_id (splitmix64, then modulo N). A sampled message keeps every
            reception of every copy of it (both paths, RSU rebroadcasts), an unsampled one none.
    none    no per-receiver rows

Sampling whole transmissions by a hash of their id, never by what happened to them, keeps the
sampled PDR and latency unbiased: whether a transmission is kept is independent of its outcome,
its distance and its time (our choice). Transmission rows (event "tx") and the hops shared by all
receivers of a transmission (receiver "") are always written; so are the online aggregates.
"""

from dataclasses import dataclass

import numpy as np

_MASK64 = (1 << 64) - 1


def splitmix64(value: int) -> int:
    """The splitmix64 finaliser of a 64-bit integer (Steele, Lea & Flood 2014): a fast, well-mixed,
    platform-independent hash, so a sample does not depend on Python's hash seed."""
    z = (value + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


@dataclass(frozen=True, kw_only=True)
class RecordLevel:
    """`keeps(msg_id)`: whether the per-receiver rows of a message are written."""

    level: str = "sample"
    """"all", "sample" or "none"."""
    sample_one_in: int = 10
    """With level "sample": 1 message in this many is kept."""

    def __post_init__(self):
        if self.level not in ("all", "sample", "none"):
            raise ValueError(f"level must be 'all', 'sample' or 'none' (got {self.level!r})")
        if self.sample_one_in < 1:
            raise ValueError(f"sample_one_in must be >= 1 (got {self.sample_one_in})")

    def keeps(self, msg_id: int) -> bool:
        if self.level == "all":
            return True
        if self.level == "none":
            return False
        return splitmix64(msg_id) % self.sample_one_in == 0

    def keeps_all(self, msg_ids: list[int]) -> np.ndarray:
        """`keeps` of each message id, as a boolean array (splitmix64 in wrapping uint64 arithmetic)."""
        if self.level != "sample":
            return np.full(len(msg_ids), self.level == "all")
        z = np.array(msg_ids, dtype=np.int64).astype(np.uint64) + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return (z ^ (z >> np.uint64(31))) % np.uint64(self.sample_one_in) == 0
