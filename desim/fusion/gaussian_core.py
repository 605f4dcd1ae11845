"""Gaussians in an evaluation, compiled (numba): desim.fusion.gaussian's precision-weighted fusion per
group and desim.fusion.transform's projection onto range, as their array code computed them.

An evaluation fuses a few dozen received points into their objects and projects them onto range; in
numpy that took some forty calls (inverses, one bincount per component, einsums). These loops do the
same float64 operations in the same order (a bincount adds its weights in index order from 0; the 2x2
inverse is the adjugate over the determinant; an einsum of two or three operands here multiplies left to
right and adds in index order; no fused multiply-adds; a division by zero gives inf or NaN as numpy's),
so the results are identical.
"""

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy")
def _inverse(a, b, c, d):
    """The inverse of [[a, b], [c, d]] as geometry.inv2 computes it: the adjugate over the determinant."""
    det = a * d - b * c
    return d / det, (b * -1.0) / det, (c * -1.0) / det, a / det


@numba.njit(cache=True, error_model="numpy")
def fuse_1d(mean, var, labels, n_groups, weight):
    """Fused (mean, var) (n_groups,) of 1-D Gaussians (n,) with health weights (n,)."""
    info_sum, info_mean_sum = np.zeros(n_groups), np.zeros(n_groups)
    for i in range(len(mean)):
        info = weight[i] / var[i]
        info_sum[labels[i]] += info
        info_mean_sum[labels[i]] += info * mean[i] if info > 0 else 0.0
    var_fused, mean_fused = np.empty(n_groups), np.empty(n_groups)
    for g in range(n_groups):
        var_fused[g] = 1.0 / info_sum[g]
        mean_fused[g] = var_fused[g] * info_mean_sum[g] if info_sum[g] > 0 else np.nan
    return mean_fused, var_fused


@numba.njit(cache=True, error_model="numpy")
def fuse_2d(mean, cov, labels, n_groups, weight):
    """Fused (mean (g, 2), cov (g, 2, 2)) in information form of 2-D Gaussians (n, 2), (n, 2, 2) with
    health weights (n,)."""
    info_sum, info_mean_sum = np.zeros((n_groups, 4)), np.zeros((n_groups, 2))
    for i in range(len(mean)):
        i00, i01, i10, i11 = _inverse(cov[i, 0, 0], cov[i, 0, 1], cov[i, 1, 0], cov[i, 1, 1])
        w, g = weight[i], labels[i]
        i00, i01, i10, i11 = w * i00, w * i01, w * i10, w * i11
        info_sum[g, 0] += i00
        info_sum[g, 1] += i01
        info_sum[g, 2] += i10
        info_sum[g, 3] += i11
        info_mean_sum[g, 0] += i00 * mean[i, 0] + i01 * mean[i, 1]
        info_mean_sum[g, 1] += i10 * mean[i, 0] + i11 * mean[i, 1]
    mean_fused, cov_fused = np.empty((n_groups, 2)), np.empty((n_groups, 2, 2))
    for g in range(n_groups):
        c00, c01, c10, c11 = _inverse(info_sum[g, 0], info_sum[g, 1], info_sum[g, 2], info_sum[g, 3])
        cov_fused[g, 0, 0], cov_fused[g, 0, 1], cov_fused[g, 1, 0], cov_fused[g, 1, 1] = c00, c01, c10, c11
        mean_fused[g, 0] = c00 * info_mean_sum[g, 0] + c01 * info_mean_sum[g, 1]
        mean_fused[g, 1] = c10 * info_mean_sum[g, 0] + c11 * info_mean_sum[g, 1]
    return mean_fused, cov_fused


@numba.njit(cache=True, error_model="numpy")
def to_range(xy, cov, sensor_x, sensor_y):
    """desim.fusion.transform.to_range: range (n,) and its variance u^T P u along the line of sight u."""
    n = len(xy)
    range_m, var_m2 = np.empty(n), np.empty(n)
    for i in range(n):
        dx, dy = xy[i, 0] - sensor_x, xy[i, 1] - sensor_y
        r = np.hypot(dx, dy)
        range_m[i] = r
        if r > 0:
            u0, u1 = dx / r, dy / r
            p = cov[i]
            t00, t01, t10, t11 = u0 * p[0, 0] * u0, u0 * p[0, 1] * u1, u1 * p[1, 0] * u0, u1 * p[1, 1] * u1
            # numpy's einsum adds the four in order, but for one point it sums each row first
            var_m2[i] = (t00 + t01) + (t10 + t11) if n == 1 else t00 + t01 + t10 + t11
        else:
            var_m2[i] = 0.5 * ((0.0 + cov[i, 0, 0]) + cov[i, 1, 1])  # np.trace sums from 0
    return range_m, var_m2


@numba.njit(cache=True, error_model="numpy")
def predicted(xy, vel, cov, vel_cov, pos_vel_cov, dt_s, dt3_s3, q_m2ps3):
    """desim.fusion.transform.predict_to of n estimates over dt_s (n,) (dt3_s3: its cubes, from numpy):
    xy + v dt, and cov + dt (Ppv + Ppv^T) + dt^2 Pv + (q dt^3 / 3) I, added in that order."""
    n = len(xy)
    xy_out, cov_out = np.empty((n, 2)), np.empty((n, 2, 2))
    for i in range(n):
        dt = dt_s[i]
        noise = q_m2ps3 * dt3_s3[i] / 3.0
        for a in range(2):
            xy_out[i, a] = xy[i, a] + vel[i, a] * dt
            for b in range(2):
                p = cov[i, a, b] + dt * (pos_vel_cov[i, a, b] + pos_vel_cov[i, b, a])
                cov_out[i, a, b] = (p + dt * dt * vel_cov[i, a, b]) + noise * (1.0 if a == b else 0.0)
    return xy_out, cov_out
