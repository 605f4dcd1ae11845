"""Segmentation's per-point passes compiled (numba): desim.perception.segmentation's clusters of a frame.

The array form took some forty numpy calls a frame (comparisons of neighbouring points, cumulative sums,
bincounts, np.minimum.at / np.maximum.at: ~0.6 ms for the dense road's 60 scans). These loops do the same
float64 operations in the same order (hypot is the C library's, as numpy's; a bincount adds in index order;
numpy's minimum and maximum), so the clusters are identical; cosines, sines, arctan2 and the angle wrap
stay numpy's (its SIMD forms differ from the C library's in the last bits).
"""

import numba
import numpy as np

from desim import fused
from desim.fused import maximum, minimum
from desim.numba_cache import depends_on

depends_on(__file__, fused.__file__)


@numba.njit(cache=True, inline="always")
def _compatible(x_m, y_m, r_m, a, b, beams_apart, step_rad, gap_m, gap_factor, max_missing_beams):
    """Whether point b may join the cluster whose last point is a."""
    gate_m = maximum(gap_m, gap_factor * r_m[a] * step_rad)
    return np.hypot(x_m[b] - x_m[a], y_m[b] - y_m[a]) <= gate_m and beams_apart <= max_missing_beams + 1


@numba.njit(cache=True)
def clusters(x_m, y_m, r_m, beam, sensor, beams, step_rad, gap_m, gap_factor, max_missing_beams):
    """Cluster id of each point (by sensor, then angular order), the clusters' point counts and the sums
    of their points' x and y: a point joins its predecessor's cluster if compatible; the last cluster of a
    scan merges into its first across the 0/360 deg seam if compatible (the other ids close up)."""
    n = len(r_m)
    cid = np.empty(n, np.int64)
    first = np.empty(n, np.int64)  # each sensor's first point
    n_sensors, c = 0, -1
    for i in range(n):
        if i == 0 or sensor[i] != sensor[i - 1]:
            first[n_sensors] = i
            n_sensors += 1
            c += 1
        elif not _compatible(x_m, y_m, r_m, i - 1, i, beam[i] - beam[i - 1], step_rad, gap_m, gap_factor,
                             max_missing_beams):  # fmt: skip
            c += 1
        cid[i] = c
    into = np.full(n, -1, np.int64)  # a merged cluster: the first cluster of its sensor
    for s in range(n_sensors):
        f = first[s]
        last = first[s + 1] - 1 if s + 1 < n_sensors else n - 1
        seam = beam[f] + beams - beam[last]
        if cid[f] != cid[last] and _compatible(x_m, y_m, r_m, last, f, seam, step_rad, gap_m, gap_factor,
                                               max_missing_beams):  # fmt: skip
            into[cid[last]] = cid[f]
    remap = np.empty(n, np.int64)  # ids closed up over the merged ones; a merged one takes its target's
    closed = 0
    for j in range(n):
        closed += into[j] >= 0
        remap[j] = j - closed
    targets = remap.copy()
    for j in range(n):
        if into[j] >= 0:
            targets[j] = remap[into[j]]
    k = 0
    for i in range(n):
        cid[i] = targets[cid[i]]
        k = max(k, cid[i] + 1)
    n_points = np.zeros(k, np.int64)
    x_sum, y_sum = np.zeros(k), np.zeros(k)
    for i in range(n):
        n_points[cid[i]] += 1
        x_sum[cid[i]] += x_m[i]
        y_sum[cid[i]] += y_m[i]
    return cid, n_points, x_sum, y_sum


@numba.njit(cache=True)
def extents(cid, k, rel_rad, r_m):
    """Per cluster: the least and largest angle of its points from its bearing (rel_rad) and the least and
    largest range (np.minimum.at / np.maximum.at from +-inf)."""
    rel_lo, rel_hi = np.full(k, np.inf), np.full(k, -np.inf)
    r_lo, r_hi = np.full(k, np.inf), np.full(k, -np.inf)
    for i in range(len(cid)):
        c = cid[i]
        rel_lo[c], rel_hi[c] = minimum(rel_lo[c], rel_rad[i]), maximum(rel_hi[c], rel_rad[i])
        r_lo[c], r_hi[c] = minimum(r_lo[c], r_m[i]), maximum(r_hi[c], r_m[i])
    return rel_lo, rel_hi, r_lo, r_hi
