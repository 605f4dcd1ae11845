"""The grading's per-evaluation array steps, compiled (numba): desim.truth.grading without numpy calls.

Every fusion evaluation is graded twice (FN events, case c) against a few dozen neighbours; in numpy the
neighbour search and the gated assignment's set-up took some forty calls on arrays of a few dozen
elements. These loops do the same float64 operations in the same order (hypot is the C library's, as
numpy's; the assignment's cost for pairs beyond the gate is numpy's pairwise sum of the allowed ones, as
np.sum gives it), so the neighbours, costs and pairs are identical.
"""

import numba
import numpy as np


@numba.njit(cache=True)
def pairwise_sum(values):
    """np.sum of a contiguous 1-d float64 array: numpy's pairwise summation (eight partial sums over a
    block of up to 128 values; a longer run is split in halves, the first a multiple of eight), so the
    same rounding. The halves are walked with a stack (a recursive function is not cached safely)."""
    lo, n = np.zeros(64, np.int64), np.zeros(64, np.int64)
    step, left = np.zeros(64, np.int64), np.zeros(64)
    lo[0], n[0], top, value = 0, len(values), 0, 0.0
    while top >= 0:
        if n[top] <= 128:
            value = _block_sum(values, lo[top], n[top])
            top -= 1
            continue
        half = n[top] // 2
        half -= half % 8
        if step[top] == 0:  # the first half
            step[top] = 1
            lo[top + 1], n[top + 1], step[top + 1] = lo[top], half, 0
            top += 1
        elif step[top] == 1:  # then the second, the first's sum kept
            step[top], left[top] = 2, value
            lo[top + 1], n[top + 1], step[top + 1] = lo[top] + half, n[top] - half, 0
            top += 1
        else:
            value = left[top] + value
            top -= 1
    return value


@numba.njit(cache=True)
def _block_sum(a, lo, n):
    """numpy's pairwise sum of a[lo:lo + n], n <= 128."""
    if n < 8:
        total = 0.0
        for i in range(lo, lo + n):
            total += a[i]
        return total
    r = a[lo : lo + 8].copy()
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        total += a[lo + i]
        i += 1
    return total


@numba.njit(cache=True)
def neighbour_rows(x_m, y_m, length_m, width_m, row, own_x_m, own_y_m, points_xy_m, range_m, tolerance_m):
    """grading.Neighbours.of: the World rows other than `row` within the reach of the AV at own_x/y_m, and
    the clearance every vehicle left out keeps from the points (points_xy_m (p, 2)); every other row and
    inf where a point or a size is not finite."""
    half_diagonal_m = 0.0
    for i in range(len(length_m)):
        half_diagonal_m = _max(half_diagonal_m, np.hypot(length_m[i], width_m[i]))
    half_diagonal_m /= 2
    farthest_m = 0.0
    for i in range(len(points_xy_m)):
        farthest_m = _max(farthest_m, np.hypot(points_xy_m[i, 0] - own_x_m, points_xy_m[i, 1] - own_y_m))
    reach_m = farthest_m + tolerance_m + 1.0 + half_diagonal_m
    finite = np.isfinite(reach_m)
    reach_m = max(range_m, reach_m)
    inside = np.zeros(len(x_m), np.bool_)
    for i in range(len(x_m)):
        inside[i] = (not finite) or np.hypot(x_m[i] - own_x_m, y_m[i] - own_y_m) <= reach_m
    inside[row] = False
    return np.flatnonzero(inside), reach_m - farthest_m - half_diagonal_m if finite else np.inf


@numba.njit(cache=True, inline="always")
def _max(a, b):
    """The larger, NaN if either is (as numpy's max)."""
    return b if b > a or b != b else a


@numba.njit(cache=True)
def gated_cost(distance_m, gate_m):
    """grading.assign's problem: the estimates (rows) and vehicles (columns) with a pair within the gate,
    their (r, c) costs (the distance; a pair beyond the gate costs the sum of the allowed ones plus 1) and
    which pairs are allowed."""
    p, b = distance_m.shape
    row_ok, col_ok = np.zeros(p, np.bool_), np.zeros(b, np.bool_)
    for i in range(p):
        for j in range(b):
            if distance_m[i, j] <= gate_m:
                row_ok[i] = col_ok[j] = True
    rows, cols = np.flatnonzero(row_ok), np.flatnonzero(col_ok)
    cost = np.empty((len(rows), len(cols)))
    ok = np.empty((len(rows), len(cols)), np.bool_)
    allowed = np.empty(len(rows) * len(cols))
    n = 0
    for i in range(len(rows)):
        for j in range(len(cols)):
            d = distance_m[rows[i], cols[j]]
            cost[i, j], ok[i, j] = d, d <= gate_m
            if ok[i, j]:
                allowed[n] = d
                n += 1
    beyond = pairwise_sum(allowed[:n]) + 1.0
    for i in range(len(rows)):
        for j in range(len(cols)):
            if not ok[i, j]:
                cost[i, j] = beyond
    return rows, cols, cost, ok


@numba.njit(cache=True)
def assigned_pairs(distance_m, sigma_m, rows, cols, ok, r, c):
    """grading.assign's answer from the solved pairs (r, c) of `gated_cost`'s problem: per vehicle its
    estimate (-1), distance (inf) and sigma (nan); per estimate whether it went to a vehicle."""
    p, b = distance_m.shape
    estimate, assigned = np.full(b, -1), np.zeros(p, np.bool_)
    for k in range(len(r)):
        if ok[r[k], c[k]]:
            estimate[cols[c[k]]] = rows[r[k]]
            assigned[rows[r[k]]] = True
    distance, sigma = np.full(b, np.inf), np.full(b, np.nan)
    for j in range(b):
        if estimate[j] >= 0:
            distance[j] = distance_m[estimate[j], j]
            sigma[j] = sigma_m[estimate[j]]
    return estimate, distance, sigma, assigned


@numba.njit(cache=True)
def local_misses(x_m, y_m, others, own_x_m, own_y_m, range_m, sigma_tolerance_m, local, final):
    """fn_events' misses among the vehicles at World rows `others` (the Assignment columns): their distance
    from the AV, and of those within range_m the columns the local map missed or holds too uncertain
    (local: (estimate, sigma) per column), whether each was missed and whether the final map passed it."""
    local_estimate, local_sigma = local
    final_estimate, final_sigma = final
    n = len(others)
    distance_m = np.empty(n)
    columns, missed, passed = np.empty(n, np.int64), np.empty(n, np.bool_), np.empty(n, np.bool_)
    k = 0
    for j in range(n):
        distance_m[j] = np.hypot(x_m[others[j]] - own_x_m, y_m[others[j]] - own_y_m)
        if not distance_m[j] <= range_m:
            continue
        miss = local_estimate[j] < 0
        if miss or local_sigma[j] > sigma_tolerance_m:
            columns[k], missed[k] = j, miss
            passed[k] = final_estimate[j] >= 0 and final_sigma[j] <= sigma_tolerance_m
            k += 1
    return distance_m, columns[:k], missed[:k], passed[:k]


@numba.njit(cache=True)
def reported_at(estimate, distance_m, sigma_m, columns):
    """grading.reported at the given columns: the estimate assigned to each vehicle, else the nearest (the
    first NaN where a distance is NaN, as np.argmin); -1, inf, nan in an empty map."""
    p = distance_m.shape[0]
    k = len(columns)
    index, distance, sigma = np.full(k, -1), np.full(k, np.inf), np.full(k, np.nan)
    if p == 0:
        return index, distance, sigma
    for m in range(k):
        j = columns[m]
        i = estimate[j]
        if i < 0:
            i = 0
            for e in range(p):
                d = distance_m[e, j]
                if d != d:
                    i = e
                    break
                if d < distance_m[i, j]:
                    i = e
        index[m], distance[m], sigma[m] = i, distance_m[i, j], sigma_m[i]
    return index, distance, sigma
