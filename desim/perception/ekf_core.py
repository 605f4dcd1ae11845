"""The tracker's gate and update compiled (numba): the squared Mahalanobis distance of every (track,
measurement) pair, and the Kalman update of the measured tracks.

desim.perception.ekf's innovation and mahalanobis2 over the ~10,000 same-owner pairs of a LIDAR frame of
a dense road cost ~2.5 ms in numpy (a BLAS call per 2x2 product); this pass does the same per pair in
~0.3 ms. It repeats numpy's float64 operations in their order: the stacked 2x2 products run OpenBLAS's
dgemm, whose kernel accumulates with fused multiply-adds on this machine class (c = fma(a1, b1, a0 b0),
checked bit for bit on 332,116 pairs of a dense run), elementwise steps round each operation, and the
einsums sum their products in index order without fusing; so the gate and the posteriors are the same
values (checked bit for bit on 26,521 updates of a dense run; the golden runs check it too). The update
took ~0.5 ms a dense frame in numpy, ~0.06 ms here.
"""

import numba
import numpy as np

from desim import fused
from desim.fused import fma
from desim.numba_cache import depends_on

depends_on(__file__, fused.__file__)


@numba.njit(cache=True, error_model="numpy")
def pair_d2(x, P, track, z, R, sensor_xy_m, meas):
    """(k,) y^T S^-1 y of each pair (track[i], meas[i]): the innovation y = z - h(x) (bearing wrapped to
    (-pi, pi]) and S = H P_xy H^T + R of a range-bearing measurement from sensor_xy_m (ekf.innovation)."""
    out = np.empty(len(track))
    for k in range(len(track)):
        t, m = track[k], meas[k]
        dx = x[t, 0] - sensor_xy_m[m, 0]
        dy = x[t, 1] - sensor_xy_m[m, 1]
        r2 = dx**2 + dy**2
        r = np.sqrt(r2)
        h00, h01 = dx / r, dy / r
        h10, h11 = (dy * -1.0) / r2, dx / r2
        y0 = z[m, 0] - r
        y1 = np.pi - np.mod(np.pi - (z[m, 1] - np.arctan2(dy, dx)), 2.0 * np.pi)
        p00, p01, p10, p11 = P[t, 0, 0], P[t, 0, 1], P[t, 1, 0], P[t, 1, 1]
        a00, a01 = fma(h01, p10, h00 * p00), fma(h01, p11, h00 * p01)
        a10, a11 = fma(h11, p10, h10 * p00), fma(h11, p11, h10 * p01)
        s00 = fma(a01, h01, a00 * h00) + R[m, 0, 0]
        s01 = fma(a01, h11, a00 * h10) + R[m, 0, 1]
        s10 = fma(a11, h01, a10 * h00) + R[m, 1, 0]
        s11 = fma(a11, h11, a10 * h10) + R[m, 1, 1]
        det = s00 * s11 - s01 * s10
        i00, i01, i10, i11 = s11 / det, (s01 * -1.0) / det, (s10 * -1.0) / det, s00 / det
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
        r2 = dx**2 + dy**2
        r = np.sqrt(r2)
        H[0, 0], H[0, 1], H[1, 0], H[1, 1] = dx / r, dy / r, (dy * -1.0) / r2, dx / r2
        for i in range(4):
            for j in range(2):
                PHt[i, j] = fma(P[k, i, 1], H[j, 1], P[k, i, 0] * H[j, 0])
        s00 = fma(H[0, 1], PHt[1, 0], H[0, 0] * PHt[0, 0]) + R[k, 0, 0]
        s01 = fma(H[0, 1], PHt[1, 1], H[0, 0] * PHt[0, 1]) + R[k, 0, 1]
        s10 = fma(H[1, 1], PHt[1, 0], H[1, 0] * PHt[0, 0]) + R[k, 1, 0]
        s11 = fma(H[1, 1], PHt[1, 1], H[1, 0] * PHt[0, 1]) + R[k, 1, 1]
        det = s00 * s11 - s01 * s10
        S_inv[0, 0], S_inv[0, 1], S_inv[1, 0], S_inv[1, 1] = (
            s11 / det,
            (s01 * -1.0) / det,
            (s10 * -1.0) / det,
            s00 / det,
        )
        for i in range(4):
            for j in range(2):
                K[i, j] = fma(PHt[i, 1], S_inv[1, j], PHt[i, 0] * S_inv[0, j])
        for i in range(4):
            for j in range(4):
                P_kh[i, j] = P[k, i, j] - fma(K[i, 1], PHt[j, 1], K[i, 0] * PHt[j, 0])
        y0 = z[k, 0] - r
        y1 = np.pi - np.mod(np.pi - (z[k, 1] - np.arctan2(dy, dx)), 2.0 * np.pi)
        for i in range(4):
            x_post[k, i] = x[k, i] + (K[i, 0] * y0 + K[i, 1] * y1)
            for j in range(4):
                P_post[k, i, j] = 0.5 * (P_kh[i, j] + P_kh[j, i])
    return x_post, P_post
