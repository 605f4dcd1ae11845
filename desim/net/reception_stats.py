"""Online aggregates of the radio, kept as the run goes whatever output.receptions says (bounded memory).

reception_counts: candidate receptions per (cls, simulated, path, channel, relay, distance bin, outcome):
    count. Distance bins are DISTANCE_BIN_M wide from 0 (distance_lo_m, distance_hi_m); the last bin
    is open (distance_hi_m inf); receptions without a distance (cellular) have null bounds. PDR by
    distance = delivered / all outcomes of a bin.
latency_histograms: per (cls, simulated, path, channel, relay, hop): count of latencies in
    [lower_s, upper_s). hop "end_to_end" is generation to the receiver's host of delivered receptions
    (the `messages` latency_s); the others are the `latency` table's hops. Bins are log-spaced,
    BINS_PER_DECADE per decade from MIN_LATENCY_S (below it: one bin from 0), last bin open.
"""

from bisect import bisect_right

import numba
import numpy as np
import pyarrow as pa

from desim.net.frames import OUTCOMES
from radio_models import compiled

DISTANCE_BIN_M = 50.0
"""PDR distance bin (our choice; the report's PDR figure uses the same bins)."""
DISTANCE_BINS = 200
"""Bins up to 10 km; farther receptions fall in the last, open bin (our choice)."""
MIN_LATENCY_S, BINS_PER_DECADE, DECADES = 1e-6, 50, 8
"""Latency bins 1 us .. 100 s, 50 per decade: a bin is 4.7 % wide, the error bound of a quantile
read from the histogram (our choice)."""
LATENCY_EDGES_S = np.concatenate(
    ([0.0], MIN_LATENCY_S * 10.0 ** (np.arange(BINS_PER_DECADE * DECADES + 1) / BINS_PER_DECADE))
)
"""Lower edges of the latency bins, s; the last bin is [LATENCY_EDGES_S[-1], inf)."""
_EDGES_S = LATENCY_EDGES_S.tolist()
"""LATENCY_EDGES_S as floats, for one latency's bin by bisect (the bin np.searchsorted gives)."""
END_TO_END = "end_to_end"

KEY_SCHEMA = {
    "cls": pa.string(),
    "simulated": pa.bool_(),
    "path": pa.string(),
    "channel": pa.int16(),
    "relay": pa.string(),
}
RECEPTION_COUNTS_SCHEMA = {
    **KEY_SCHEMA,
    "distance_lo_m": pa.float64(),
    "distance_hi_m": pa.float64(),
    "outcome": pa.string(),
    "count": pa.int64(),
}
LATENCY_HISTOGRAMS_SCHEMA = {
    **KEY_SCHEMA,
    "hop": pa.string(),
    "lower_s": pa.float64(),
    "upper_s": pa.float64(),
    "count": pa.int64(),
}
StreamKey = tuple[str, bool, str, int, str]
"""(cls, simulated, path, channel, relay)."""


class ReceptionCounts:
    """Candidate receptions counted per StreamKey, distance bin and outcome code."""

    def __init__(self):
        self.counts: dict[StreamKey, np.ndarray] = {}
        """key -> ((DISTANCE_BINS + 1) x len(OUTCOMES)) counts, flat; row DISTANCE_BINS: no distance."""

    def add(self, key: StreamKey, distance_m: np.ndarray | None, outcome: np.ndarray) -> None:
        """`distance_m`: (n,) m or None; `outcome`: (n,) outcome codes (desim.net.frames.OUTCOMES)."""
        outcome = np.asarray(outcome, dtype=np.int8)
        if distance_m is None:
            distance_m = np.full(len(outcome), np.nan)  # the bin of unknown distances
        counts = self.counts.get(key)
        if counts is None:
            counts = self.counts[key] = np.zeros((DISTANCE_BINS + 1) * len(OUTCOMES), dtype=np.int64)
        _bin_receptions(counts, np.asarray(distance_m, dtype=float), outcome, DISTANCE_BIN_M, DISTANCE_BINS)

    def add_counts(self, key: StreamKey, counts: np.ndarray) -> None:
        """Add counts already binned as `counts` holds them (desim.net.tap_dsrc.Tally)."""
        _accumulate(self.counts, key, counts)

    def write(self, table) -> None:
        """The non-zero counts as rows of `table` (RECEPTION_COUNTS_SCHEMA)."""
        n_out = len(OUTCOMES)
        for key, counts in sorted(self.counts.items()):
            (idx,) = np.nonzero(counts)
            rows, outcomes = np.divmod(idx, n_out)
            known = rows < DISTANCE_BINS
            lo = np.where(known, rows * DISTANCE_BIN_M, np.nan)
            hi = np.where(rows == DISTANCE_BINS - 1, np.inf, lo + DISTANCE_BIN_M)
            _extend_key(
                table,
                key,
                distance_lo_m=[float(v) if k else None for v, k in zip(lo, known, strict=True)],
                distance_hi_m=[float(v) if k else None for v, k in zip(hi, known, strict=True)],
                outcome=[OUTCOMES[o] for o in outcomes],
                count=counts[idx],
            )


class LatencyHistograms:
    """Latencies counted per (StreamKey, hop) in the LATENCY_EDGES_S bins."""

    def __init__(self):
        self.counts: dict[tuple[StreamKey, str], np.ndarray] = {}
        """(key, hop) -> counts per LATENCY_EDGES_S bin (a key only once it has a finite latency)."""

    def add(self, key: StreamKey, hop: str, latency_s) -> None:
        """`latency_s`: a float or (n,) array, s (non-finite values are skipped)."""
        if type(latency_s) is float:
            self._add_one(key, hop, latency_s)
            return
        values = np.asarray(latency_s, dtype=float).reshape(-1)
        counts = self.counts.get((key, hop))
        if counts is not None:
            _bin_latencies(counts, values, LATENCY_EDGES_S)
            return
        counts = np.zeros(len(LATENCY_EDGES_S), dtype=np.int64)
        if _bin_latencies(counts, values, LATENCY_EDGES_S):
            self.counts[(key, hop)] = counts

    def _add_one(self, key: StreamKey, hop: str, latency_s: float) -> None:
        """`add` of one latency, without arrays (most hops of a transmission are one value)."""
        if latency_s - latency_s != 0.0:  # NaN or infinite
            return
        counts = self.counts.get((key, hop))
        if counts is None:
            counts = self.counts[(key, hop)] = np.zeros(len(LATENCY_EDGES_S), dtype=np.int64)
        counts[bisect_right(_EDGES_S, max(latency_s, 0.0)) - 1] += 1

    def add_counts(self, key: StreamKey, hop: str, counts: np.ndarray) -> None:
        """Add latencies already binned (per LATENCY_EDGES_S bin, at least one; desim.net.tap_dsrc.Tally)."""
        _accumulate(self.counts, (key, hop), counts)

    def quantile_s(self, keys: list[tuple[StreamKey, str]], q: float) -> float | None:
        """The q-quantile of the pooled histograms of `keys`, linear within its bin; None if empty."""
        return histogram_quantile_s([self.counts[k] for k in keys if k in self.counts], q)

    def write(self, table) -> None:
        """The non-zero bins as rows of `table` (LATENCY_HISTOGRAMS_SCHEMA)."""
        upper = np.append(LATENCY_EDGES_S[1:], np.inf)
        for (key, hop), counts in sorted(self.counts.items()):
            (idx,) = np.nonzero(counts)
            _extend_key(
                table, key, hop=hop, lower_s=LATENCY_EDGES_S[idx], upper_s=upper[idx], count=counts[idx]
            )


def histogram_quantile_s(histograms: list[np.ndarray], q: float) -> float | None:
    """q-quantile of counts over LATENCY_EDGES_S (pooled), linear within the bin; None if empty."""
    if not histograms:
        return None
    counts = np.sum(histograms, axis=0)
    total = int(counts.sum())
    if total == 0:
        return None
    cum = np.cumsum(counts)
    rank = q * total
    i = int(np.searchsorted(cum, rank, side="left"))
    i = min(i, len(counts) - 1)
    lo = LATENCY_EDGES_S[i]
    if i == len(counts) - 1:
        return float(lo)
    before = cum[i - 1] if i else 0
    frac = (rank - before) / counts[i] if counts[i] else 0.0
    return float(lo + frac * (LATENCY_EDGES_S[i + 1] - lo))


def _accumulate(held: dict, key, counts: np.ndarray) -> None:
    """Add counts into held[key] (a copy of them if the key is new)."""
    if key in held:
        held[key] += counts
    else:
        held[key] = counts.copy()


def _extend_key(table, key: StreamKey, **columns) -> None:
    cls, simulated, path, channel, relay = key
    table.extend(cls=cls, simulated=simulated, path=path, channel=channel, relay=relay, **columns)


@numba.njit(cache=True)
def distance_row(d, bin_m, n_bins):
    """The distance bin of a reception: floor(d / bin_m) of max(d, 0), the last bin open, a non-finite
    distance in row n_bins."""
    if np.isfinite(d):
        return int(min(np.floor(max(d, 0.0) / bin_m), n_bins - 1))
    return n_bins


@numba.njit(cache=True)
def _bin_receptions(counts, distance_m, outcome, bin_m, n_bins):
    """Count each reception in its (distance bin, outcome) cell of the flat `counts` (`distance_row`)."""
    n_out = len(counts) // (n_bins + 1)
    for i in range(len(distance_m)):
        counts[distance_row(distance_m[i], bin_m, n_bins) * n_out + outcome[i]] += 1


@compiled.leaf
def latency_bin(v, edges_s):
    """The bin of a latency v ([edges_s[i], edges_s[i + 1]), negative ones in the first), -1 if not finite:
    the one np.searchsorted(edges_s, v, "right") - 1 gives, found from its log-spaced guess
    (LATENCY_EDGES_S: bin 1 + floor(BINS_PER_DECADE log10(v / MIN_LATENCY_S))) moved to the edges that hold
    v (2.7x faster than a bisection per value)."""
    if not np.isfinite(v):
        return -1
    last = len(edges_s) - 1
    v = max(v, 0.0)
    i = 0
    if v >= MIN_LATENCY_S:
        i = min(int(np.log10(v / MIN_LATENCY_S) * BINS_PER_DECADE) + 1, last)
    while i < last and edges_s[i + 1] <= v:
        i += 1
    while i > 0 and edges_s[i] > v:
        i -= 1
    return i


@numba.njit(cache=True)
def _bin_latencies(counts, latency_s, edges_s):
    """Count the finite latencies in their bins (`latency_bin`); returns how many were counted."""
    n = 0
    for v in latency_s:
        i = latency_bin(v, edges_s)
        if i >= 0:
            counts[i] += 1
            n += 1
    return n
