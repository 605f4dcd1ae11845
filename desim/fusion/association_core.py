"""The Mahalanobis association compiled (numba): nearest local point per received point, then the
received points no local point claimed grouped by the same gate (desim.fusion.association).

An AV's evaluation associates a few dozen points; in numpy the pairwise arrays, argmin and a scipy sparse
graph for the connected components cost ~0.9 ms of call overhead. These loops do the same float64
operations per pair in the same order (no fused multiply-adds), take the first minimum (np.argmin's
choice; a NaN distance leaves the point unclaimed, as argmin's NaN then fails the gate) and label the
components by their smallest member in order (scipy's connected_components labels), so the groups are
identical.
"""

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy")
def _d2(a_xy, a_cov, i, b_xy, b_cov, j):
    """Squared Mahalanobis distance of a_xy[i] and b_xy[j] under the sum of their covariances."""
    e0 = b_xy[j, 0] - a_xy[i, 0]
    e1 = b_xy[j, 1] - a_xy[i, 1]
    s00 = a_cov[i, 0, 0] + b_cov[j, 0, 0]
    s01 = a_cov[i, 0, 1] + b_cov[j, 0, 1]
    s10 = a_cov[i, 1, 0] + b_cov[j, 1, 0]
    s11 = a_cov[i, 1, 1] + b_cov[j, 1, 1]
    det = s00 * s11 - s01 * s10
    q = e0**2 * s11 - 2 * e0 * e1 * s01 + e1**2 * s00
    return q / det


@numba.njit(cache=True)
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@numba.njit(cache=True, error_model="numpy")
def groups(local, local_cov, other, other_cov, gate):
    """(group of each received point, number of groups): < len(local) the local point it joined, else
    len(local) + its component among the unclaimed points."""
    n, m = len(local), len(other)
    group = np.full(m, -1, np.intp)
    for j in range(m):
        best, best_d2 = -1, np.inf
        for i in range(n):
            d2 = _d2(local, local_cov, i, other, other_cov, j)
            if np.isnan(d2):
                best = -1
                break
            if best < 0 or d2 < best_d2:
                best, best_d2 = i, d2
        if best >= 0 and best_d2 <= gate:
            group[j] = best
    left = np.flatnonzero(group < 0)
    parent = np.arange(len(left))
    for a in range(len(left)):
        for b in range(a + 1, len(left)):
            if _d2(other, other_cov, left[a], other, other_cov, left[b]) <= gate:
                ra, rb = _root(parent, a), _root(parent, b)
                if ra != rb:
                    parent[max(ra, rb)] = min(ra, rb)
    label = np.full(len(left), -1, np.intp)
    count = 0
    for a in range(len(left)):
        r = _root(parent, a)
        if label[r] < 0:
            label[r] = count
            count += 1
        group[left[a]] = n + label[r]
    return group, n + count
