"""A superframe's covariance units compiled (numba): desim.messages.superframe's `_covariance_units` and
`_velocity_given_position_units` for all objects in one pass.

In numpy these took some thirty calls per superframe (0.2-0.3 ms for a dozen objects, 4 us here). The
loops repeat numpy's float64 operations in their order: the 2x2 products as OpenBLAS's dgemm computes
them on this machine class, c = fma(a1, b1, a0 b0) (checked bit for bit on 21,756 products of a dense
run), the rest one rounding per operation, the same roundings and clips of `quantise`. A position
covariance that is singular needs the pseudo-inverse: then `ok` is False and the caller takes the numpy
path.
"""

import numba
import numpy as np

from desim import fused
from desim.fused import fma, inv2
from desim.numba_cache import depends_on

depends_on(__file__, fused.__file__)

VAR_UNIT_M2, VAR_MAX, COV_MAX, GAIN_UNIT_PS, GAIN_MAX = 0.01, 65535, 32767, 0.001, 32767
"""superframe_subset.asn: varX/varY 0..65535 (65535 also "unavailable"), covXY and gains +-32767."""


@numba.njit(cache=True, inline="always")
def _clipped(x, lo, hi):
    return min(max(x, lo), hi)


@numba.njit(cache=True, inline="always")
def _var_units(var_m2):
    scaled = var_m2 / VAR_UNIT_M2
    return VAR_MAX if np.isnan(scaled) else int(_clipped(np.ceil(scaled - 1e-9), 0, VAR_MAX))


@numba.njit(cache=True, error_model="numpy")
def _units(c00, c01, c11, out, k):
    """out[k] = varX, varY, covXY units of the covariance [[c00, c01], [., c11]] (`_covariance_units`)."""
    vu0, vu1 = _var_units(c00), _var_units(c11)
    correlation = c01 / np.sqrt(c00 * c11)
    if not np.isnan(correlation):
        correlation = _clipped(correlation, -1.0, 1.0)
    scaled = correlation * np.sqrt(float(vu0 * vu1)) / 1.0
    out[k, 0], out[k, 1] = vu0, vu1
    out[k, 2] = 0 if np.isnan(scaled) else int(_clipped(np.trunc(scaled), -COV_MAX, COV_MAX))


@numba.njit(cache=True, error_model="numpy")
def covariance_units(cov_m2):
    """(k, 3) int64 units of (k, 2, 2) covariances (superframe._covariance_units)."""
    out = np.empty((len(cov_m2), 3), np.int64)
    for k in range(len(cov_m2)):
        _units(cov_m2[k, 0, 0], cov_m2[k, 0, 1], cov_m2[k, 1, 1], out, k)
    return out


@numba.njit(cache=True, error_model="numpy")
def velocity_given_position_units(pos_units, vel_cov, pos_vel_cov):
    """(gain units (k, 4), velocity covariance units (k, 3), ok) as superframe._velocity_given_position_units;
    ok False (and the arrays unfinished) where a finite object's sent position covariance is singular."""
    k_n = len(pos_units)
    gain_units, vel_units = np.empty((k_n, 4), np.int64), np.empty((k_n, 3), np.int64)
    vp = np.empty((2, 2))
    s = np.empty((2, 2))
    g = np.empty((2, 2))
    t1 = np.empty((2, 2))
    left = np.empty((2, 2))
    for k in range(k_n):
        s[0, 0], s[0, 1] = pos_units[k, 0] * 0.01, pos_units[k, 2] * 0.01
        s[1, 0], s[1, 1] = pos_units[k, 2] * 0.01, pos_units[k, 1] * 0.01
        finite = True
        for i in range(2):
            for j in range(2):
                vp[i, j] = pos_vel_cov[k, j, i]
                finite = finite and np.isfinite(vp[i, j]) and np.isfinite(vel_cov[k, i, j])
        g[:] = 0.0
        if finite:
            if not s[0, 0] * s[1, 1] - s[0, 1] ** 2 > 0:
                return gain_units, vel_units, False
            i00, i01, i10, i11 = inv2(s[0, 0], s[0, 1], s[1, 0], s[1, 1])
            for i in range(2):
                g[i, 0] = fma(vp[i, 1], i10, vp[i, 0] * i00)
                g[i, 1] = fma(vp[i, 1], i11, vp[i, 0] * i01)
        for i in range(2):
            for j in range(2):
                scaled = g[i, j] / GAIN_UNIT_PS
                units = 0 if np.isnan(scaled) else int(_clipped(np.rint(scaled), -GAIN_MAX, GAIN_MAX))
                gain_units[k, 2 * i + j] = units
                g[i, j] = units * GAIN_UNIT_PS
        for i in range(2):
            for j in range(2):
                t1[i, j] = fma(g[i, 1], s[1, j], g[i, 0] * s[0, j])
        for i in range(2):
            for j in range(2):
                left[i, j] = (
                    vel_cov[k, i, j] - fma(t1[i, 1], g[j, 1], t1[i, 0] * g[j, 0]) if finite else np.nan
                )
        _units(
            0.5 * (left[0, 0] + left[0, 0]),
            0.5 * (left[0, 1] + left[1, 0]),
            0.5 * (left[1, 1] + left[1, 1]),
            vel_units,
            k,
        )
    return gain_units, vel_units, True
