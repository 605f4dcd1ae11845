"""The centre model compiled (numba): one pass over (track, class, aspect) instead of numpy calls.

The (k, c, a) arrays of desim.perception.centre (k tracks of every AV, c classes, a aspects: ~55,000-75,000
elements at 200 vehicles) took some fifty numpy calls per LIDAR frame, each a pass over memory.
`tabulated` does the array form's float64 operations element by element (identical results); `offsets`
and `estimates` compute the model's quantities in their own order (reciprocals for repeated divisions,
the moments summed in loop order), so their last bits differ from an array form's (tests compare them
within 1e-9 / 1e-12).
"""

import numba
import numpy as np

THIRD, TWELFTH = 1.0 / 3.0, 1.0 / 12.0
"""Variances of uniform spans (depth^2 / 3 of a half depth, w^2 / 12 of a width) as products: a division
is several times a multiplication's cost in `offsets`' inner loop (our choice; last bits only)."""


@numba.njit(cache=True)
def tabulated(theta, range_m, table, n_classes, n_r, n_a, r0_m, r1_m, x_scale, y_scale):
    """`_shown` (span, along and across offset) of every class at aspects theta (k, a) and ranges range_m
    (k,), bilinear in the flat class table (classes x ranges x aspects nodes, each node's three values
    together: aspect, then log range) from the aspect folded onto 0-90 deg (across mirrored for negative
    folded aspects). x_scale: aspect nodes per radian; y_scale: range nodes per unit of log(range / r0_m).
    A track's lookups go class by class along its aspects (the 11 MB table is read where it is near, not
    across every class at each aspect)."""
    k, a = theta.shape
    out = np.empty((3, k, n_classes, a))
    node_i, fx, sign = np.empty(a, np.int64), np.empty(a), np.empty(a)
    for t in range(k):
        y = np.log(min(max(range_m[t], r0_m), r1_m) / r0_m)
        y *= y_scale
        j = min(int(y), n_r - 2)
        fy = y - j
        for q in range(a):
            folded = theta[t, q] - np.pi * np.rint(theta[t, q] / np.pi)
            x = np.abs(folded) * x_scale
            node_i[q] = min(int(x), n_a - 2)
            fx[q] = x - node_i[q]
            sign[q] = -1.0 if folded < 0 else 1.0
        for c in range(n_classes):
            base = (c * n_r + j) * n_a
            for q in range(a):
                node = base + node_i[q]
                for r in range(3):
                    near, far = table[node, r], table[node + n_a, r]
                    near += (table[node + 1, r] - near) * fx[q]
                    far += (table[node + n_a + 1, r] - far) * fx[q]
                    near += (far - near) * fy
                    out[r, t, c, q] = near * sign[q] if r == 2 else near
    return out


@numba.njit(cache=True)
def offsets(span_m, span_sigma_m, shown_m, along_m, across_m, length_m, width_m, theta, prior, aspect_weight,
            occluded_share, full_scale, along_floor_m, across_floor_m):  # fmt: skip
    """(k, 4) centre offsets (along, its sigma, across, its sigma) of k tracks: per (class, aspect)
    hypothesis, the full and partial views' weights (likelihood of the measured span times the
    hypothesis's prior) and the partial view's along offset and offset variances (desim.perception.centre:
    `_likelihood`, `_partial_views`), summed into the weighted moments over the hypotheses in one pass
    (sums in loop order: numpy's reductions sum in other orders, so the last bits differ from the array
    form's). full_scale: (1 - occluded_share) / sqrt(2 pi)."""
    k, n_c, n_a = shown_m.shape
    out = np.empty((k, 4))
    half_cos, half_sin = np.empty(n_a), np.empty(n_a)
    for t in range(k):
        s = span_m[t]
        sigma2 = span_sigma_m[t] * span_sigma_m[t]
        for q in range(n_a):  # the aspects' box extents, once for every class
            half_cos[q] = np.abs(np.cos(theta[t, q])) / 2
            half_sin[q] = np.abs(np.sin(theta[t, q])) / 2
        w_sum = along_sum = along_sq = across_sum = across_sq = 0.0
        for c in range(n_c):
            f = shown_m[t, c]
            for q in range(n_a):
                if q == 0:  # np.gradient along the aspects: one-sided at the ends, central inside
                    g = f[1] - f[0]
                elif q == n_a - 1:
                    g = f[n_a - 1] - f[n_a - 2]
                else:
                    g = (f[q + 1] - f[q - 1]) / 2.0
                inv_sig = 1.0 / np.sqrt(g * g * TWELFTH + sigma2)
                shown = f[q]
                inv_shown = 1.0 / max(shown, 1e-9)
                z = (s - shown) * inv_sig
                full = np.exp(-0.5 * z * z) * inv_sig * full_scale
                partial = occluded_share * inv_shown if s < shown else 0.0
                hypothesis = prior[t, c] * aspect_weight[t, q]
                w_full, w_part = full * hypothesis, partial * hypothesis
                w_all = w_full + w_part
                ca = length_m[t, c] * half_cos[q]
                cb = width_m[t, c] * half_sin[q]
                middle, half_depth = min(ca, cb), max(ca, cb)
                seen = min(max(s * inv_shown, 0.0), 1.0)
                hidden = 1.0 - seen
                p_along = (along_m[t, c, q] - middle) * seen + middle
                depth = half_depth * hidden
                v = hidden * shown
                a, x = along_m[t, c, q], across_m[t, c, q]
                w_sum += w_all
                along_sum += w_full * a + w_part * p_along
                along_sq += w_full * a * a + w_part * (p_along * p_along + depth * depth * THIRD)
                across_sum += w_all * x
                across_sq += w_all * x * x + w_part * (v * v * TWELFTH)
        total = max(w_sum, 1e-300)
        along_mean, across_mean = along_sum / total, across_sum / total
        along_var, across_var = along_sq / total - along_mean**2, across_sq / total - across_mean**2
        out[t, 0] = along_mean
        out[t, 1] = np.sqrt(max(along_var, 0.0) + along_floor_m**2)
        out[t, 2] = across_mean
        out[t, 3] = np.sqrt(max(across_var, 0.0) + across_floor_m**2)
    return out


@numba.njit(cache=True)
def estimates(xy_m, cov_m2, los_rad, offsets):
    """Centre estimates (k, 2) and covariances (k, 2, 2): each centroid xy_m moved by offsets (along,
    its sigma, across, its sigma) along its line of sight los_rad and across it (90 deg counter-clockwise),
    its covariance cov_m2 plus the offsets' (sigma_along^2 u u^T + sigma_across^2 n n^T)."""
    k = len(los_rad)
    xy, cov = np.empty((k, 2)), np.empty((k, 2, 2))
    for t in range(k):
        ux, uy = np.cos(los_rad[t]), np.sin(los_rad[t])
        nx, ny = -uy, ux
        along, along_var = offsets[t, 0], offsets[t, 1] * offsets[t, 1]
        across, across_var = offsets[t, 2], offsets[t, 3] * offsets[t, 3]
        xy[t, 0] = xy_m[t, 0] + along * ux + across * nx
        xy[t, 1] = xy_m[t, 1] + along * uy + across * ny
        cov[t, 0, 0] = cov_m2[t, 0, 0] + (along_var * ux * ux + across_var * nx * nx)
        cov[t, 0, 1] = cov_m2[t, 0, 1] + (along_var * ux * uy + across_var * nx * ny)
        cov[t, 1, 0] = cov_m2[t, 1, 0] + (along_var * uy * ux + across_var * ny * nx)
        cov[t, 1, 1] = cov_m2[t, 1, 1] + (along_var * uy * uy + across_var * ny * ny)
    return xy, cov
