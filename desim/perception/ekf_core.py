"""The tracker's gate and update compiled (numba): the squared Mahalanobis distance of every (track,
measurement) pair, and the Kalman update of the measured tracks.

As stacked numpy arrays (the formulation kept in tests/unit/tracking/array_ekf.py, which the tests
compare with) the gate over the ~10,000 same-owner pairs of a dense road's LIDAR frame cost ~2.5 ms (a
BLAS call per 2x2 product) and the update ~0.5 ms; these passes take ~0.3 and ~0.06 ms. They repeat
numpy's float64 operations in their order: the stacked 2x2 products run OpenBLAS's dgemm, whose kernel
accumulates with fused multiply-adds on this machine class (c = fma(a1, b1, a0 b0), desim.fused),
elementwise steps round each operation, and the einsums sum their products in index order without
fusing; so the gate and the posteriors are the same values (checked bit for bit on 332,116 pairs and
26,521 updates of a dense run; the golden runs check it too).
"""

import numba
import numpy as np

from desim import fused
from desim.fused import fma, inv2
from desim.numba_cache import depends_on

depends_on(__file__, fused.__file__)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _range_bearing(dx, dy):
    """Range of a position (dx, dy) from the sensor, and the Jacobian of [range, bearing] in x, y."""
    r2 = dx**2 + dy**2
    r = np.sqrt(r2)
    return r, dx / r, dy / r, (dy * -1.0) / r2, dx / r2


@numba.njit(cache=True, inline="always")
def _bearing_residual(z_bearing, dx, dy):
    """z - atan2(dy, dx) wrapped to (-pi, pi] (desim.geometry.wrap_rad)."""
    return np.pi - np.mod(np.pi - (z_bearing - np.arctan2(dy, dx)), 2.0 * np.pi)


@numba.njit(cache=True, error_model="numpy")
def pair_d2(x, P, track, z, R, sensor_xy_m, meas):
    """(k,) y^T S^-1 y of each pair (track[i], meas[i]): the innovation y = z - h(x) (bearing wrapped to
    (-pi, pi]) and S = H P_xy H^T + R of a range-bearing measurement from sensor_xy_m."""
    out = np.empty(len(track))
    for k in range(len(track)):
        t, m = track[k], meas[k]
        dx = x[t, 0] - sensor_xy_m[m, 0]
        dy = x[t, 1] - sensor_xy_m[m, 1]
        r, h00, h01, h10, h11 = _range_bearing(dx, dy)
        y0, y1 = z[m, 0] - r, _bearing_residual(z[m, 1], dx, dy)
        p00, p01, p10, p11 = P[t, 0, 0], P[t, 0, 1], P[t, 1, 0], P[t, 1, 1]
        a00, a01 = fma(h01, p10, h00 * p00), fma(h01, p11, h00 * p01)
        a10, a11 = fma(h11, p10, h10 * p00), fma(h11, p11, h10 * p01)
        s00 = fma(a01, h01, a00 * h00) + R[m, 0, 0]
        s01 = fma(a01, h11, a00 * h10) + R[m, 0, 1]
        s10 = fma(a11, h01, a10 * h00) + R[m, 1, 0]
        s11 = fma(a11, h11, a10 * h10) + R[m, 1, 1]
        i00, i01, i10, i11 = inv2(s00, s01, s10, s11)
        out[k] = y0 * i00 * y0 + y0 * i01 * y1 + y1 * i10 * y0 + y1 * i11 * y1
    return out


@numba.njit(cache=True, error_model="numpy")
def update(x, P, z, R, sensor_xy_m):
    """Posterior (k, 4), (k, 4, 4) of measured tracks x, P with range-bearing measurements z from
    sensor_xy_m (ekf.update): gain K = P H^T S^-1, x + K (z - h) (bearing wrapped), (I - K H) P
    symmetrised, H = [Hxy, 0] the Jacobian of h in the position."""
    x_post, P_post = np.empty_like(x), np.empty_like(P)
    H, PHt, S_inv = np.empty((2, 2)), np.empty((4, 2)), np.empty((2, 2))
    K, P_kh = np.empty((4, 2)), np.empty((4, 4))
    for k in range(len(x)):
        dx = x[k, 0] - sensor_xy_m[k, 0]
        dy = x[k, 1] - sensor_xy_m[k, 1]
        r, H[0, 0], H[0, 1], H[1, 0], H[1, 1] = _range_bearing(dx, dy)
        for i in range(4):
            for j in range(2):
                PHt[i, j] = fma(P[k, i, 1], H[j, 1], P[k, i, 0] * H[j, 0])
        s00 = fma(H[0, 1], PHt[1, 0], H[0, 0] * PHt[0, 0]) + R[k, 0, 0]
        s01 = fma(H[0, 1], PHt[1, 1], H[0, 0] * PHt[0, 1]) + R[k, 0, 1]
        s10 = fma(H[1, 1], PHt[1, 0], H[1, 0] * PHt[0, 0]) + R[k, 1, 0]
        s11 = fma(H[1, 1], PHt[1, 1], H[1, 0] * PHt[0, 1]) + R[k, 1, 1]
        S_inv[0, 0], S_inv[0, 1], S_inv[1, 0], S_inv[1, 1] = inv2(s00, s01, s10, s11)
        for i in range(4):
            for j in range(2):
                K[i, j] = fma(PHt[i, 1], S_inv[1, j], PHt[i, 0] * S_inv[0, j])
        for i in range(4):
            for j in range(4):
                P_kh[i, j] = P[k, i, j] - fma(K[i, 1], PHt[j, 1], K[i, 0] * PHt[j, 0])
        y0, y1 = z[k, 0] - r, _bearing_residual(z[k, 1], dx, dy)
        for i in range(4):
            x_post[k, i] = x[k, i] + (K[i, 0] * y0 + K[i, 1] * y1)
            for j in range(4):
                P_post[k, i, j] = 0.5 * (P_kh[i, j] + P_kh[j, i])
    return x_post, P_post
