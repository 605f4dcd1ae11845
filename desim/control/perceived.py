"""What every AV under control perceives now, all AVs at once: its own confirmed tracks plus the objects
it took from the fused map at its last evaluation (its detected FNs), both predicted to now at constant
velocity. Objects from fusion older than the fusion window are dropped; with fusion off only tracks remain.
"""

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np

from desim.fusion.records import Correction
from desim.perception.pipeline import Perception


class Perceived(NamedTuple):
    """Every perceived object of the AVs under control, (n,) or (n, 2), local tracks first."""

    owner: np.ndarray
    """Int: index i of the AV that perceives it (as in the ids given)."""
    xy_m: np.ndarray
    """(n, 2) position now, network coordinates."""
    vel_mps: np.ndarray
    """(n, 2) velocity."""
    from_fusion: np.ndarray
    """Bool: from the fused map, not from the AV's own tracks."""


def perceive(
    ids: Sequence[str],
    now_s: float,
    *,
    perception: Perception,
    corrections: Mapping[str, Correction] | None,
    window_s: float,
) -> Perceived:
    """What AVs `ids` perceive at now_s, from Perception's tracks (`.tracks`, `.owner`: AV id -> its
    owner index in them) and fusion's corrections (None: fusion off) younger than window_s."""
    tracks, owner_of = perception.tracks, perception.owner
    # Perception's owner index -> index into ids; the extra last entry (no track's) takes AVs without one
    to_i = np.empty(len(owner_of) + 1, dtype=int)
    to_i.fill(-1)
    to_i[[owner_of.get(v, -1) for v in ids]] = np.arange(len(ids))
    i_of = to_i[tracks.owner]
    confirmed = (tracks.is_confirmed & (i_of >= 0)).nonzero()[0]
    x = tracks.x[confirmed]
    dt_s = now_s - tracks.t_s if tracks.t_s is not None else 0.0
    owner, xy_m, vel_mps = i_of[confirmed], x[:, :2] + x[:, 2:] * dt_s, x[:, 2:]
    fresh = [] if corrections is None else _fresh(ids, now_s, corrections, window_s)
    if fresh:
        index, taken = zip(*fresh, strict=True)
        counts = [len(c.xy_m) for c in taken]
        vel = np.concatenate([c.vel_mps for c in taken])
        age_s = np.repeat([now_s - c.t_s for c in taken], counts)
        owner = np.concatenate((owner, np.repeat(index, counts)))
        xy_m = np.concatenate((xy_m, np.concatenate([c.xy_m for c in taken]) + vel * age_s[:, None]))
        vel_mps = np.concatenate((vel_mps, vel))
    return Perceived(owner, xy_m, vel_mps, np.arange(len(owner)) >= len(confirmed))


def _fresh(
    ids: Sequence[str], now_s: float, corrections: Mapping[str, Correction], window_s: float
) -> list[tuple[int, Correction]]:
    """(index into ids, correction) of the AVs whose last correction has objects and is within the window."""
    fresh = []
    for i, vid in enumerate(ids):
        c = corrections.get(vid)
        if c is not None and len(c.xy_m) and now_s - c.t_s <= window_s:
            fresh.append((i, c))
    return fresh
