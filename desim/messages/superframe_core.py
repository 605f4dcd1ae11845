"""A superframe's covariance units compiled (numba): desim.messages.superframe's `_covariance_units` and
`_velocity_given_position_units` for all objects in one pass, and the decoded objects in SI (`decoded`).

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
from desim.messages import superframe_uper
from desim.numba_cache import depends_on

depends_on(__file__, fused.__file__, superframe_uper.__file__)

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


_COLUMN = {name: i for i, (name, _, _) in enumerate(superframe_uper.OBJECT_LAYOUT)}
OFF_X, OFF_Y, VEL_X, VEL_Y, VAR_X, VAR_Y, COV_XY, AGE_MS = (
    _COLUMN[n] for n in ("offsetX", "offsetY", "velX", "velY", "varX", "varY", "covXY", "ageMs")
)
GAIN_XX, GAIN_XY, GAIN_YX, GAIN_YY, VEL_VAR_X, VEL_VAR_Y, VEL_COV_XY = (
    _COLUMN[n] for n in ("gainXX", "gainXY", "gainYX", "gainYY", "velVarX", "velVarY", "velCovXY")
)
"""Columns of a decoded object table (superframe_uper.OBJECT_LAYOUT's order)."""
POSITION_NOT_PSD, VELOCITY_NOT_PSD = 1, 2
"""`decoded`'s failures: a position or velocity covariance that is not positive semi-definite."""


@numba.njit(cache=True, error_model="numpy")
def decoded(table, ref_x_m, ref_y_m):
    """The objects of a decoded table (k, members) in SI units, packed as desim.fusion.received_core's
    rows (position, velocity, covariance, velocity covariance, position-velocity covariance row-major,
    age), as desim.messages.superframe.decode_superframe computes them: the covariances from their units,
    Pv = W + G Pp G^T and Ppv = (G Pp)^T (`fma` where numpy's matmul runs dgemm). Returns (packed, 0) or
    (packed unfinished, POSITION_NOT_PSD / VELOCITY_NOT_PSD) where some object's is not."""
    k_n = len(table)
    out = np.empty((k_n, 17))
    for k in range(k_n):
        row = table[k]
        if row[COV_XY] ** 2 > row[VAR_X] * row[VAR_Y]:
            return out, POSITION_NOT_PSD
    for k in range(k_n):
        row = table[k]
        if row[VEL_COV_XY] ** 2 > row[VEL_VAR_X] * row[VEL_VAR_Y]:
            return out, VELOCITY_NOT_PSD
    p = np.empty((2, 2))
    g = np.empty((2, 2))
    vp = np.empty((2, 2))
    for k in range(k_n):
        row, o = table[k], out[k]
        o[0] = ref_x_m + row[OFF_X] * 0.1
        o[1] = ref_y_m + row[OFF_Y] * 0.1
        o[2], o[3] = row[VEL_X] * 0.02, row[VEL_Y] * 0.02
        p[0, 0], p[0, 1], p[1, 0], p[1, 1] = (
            row[VAR_X] * 0.01,
            row[COV_XY] * 0.01,
            row[COV_XY] * 0.01,
            row[VAR_Y] * 0.01,
        )
        g[0, 0], g[0, 1], g[1, 0], g[1, 1] = (
            row[GAIN_XX] * 0.001,
            row[GAIN_XY] * 0.001,
            row[GAIN_YX] * 0.001,
            row[GAIN_YY] * 0.001,
        )
        for i in range(2):
            for j in range(2):
                vp[i, j] = fma(g[i, 1], p[1, j], g[i, 0] * p[0, j])  # G Pp
        w = (row[VEL_VAR_X] * 0.01, row[VEL_COV_XY] * 0.01, row[VEL_COV_XY] * 0.01, row[VEL_VAR_Y] * 0.01)
        for i in range(2):
            for j in range(2):
                o[4 + 2 * i + j] = p[i, j]
                o[8 + 2 * i + j] = w[2 * i + j] + fma(vp[i, 1], g[j, 1], vp[i, 0] * g[j, 0])  # + (G Pp) G^T
                o[12 + 2 * i + j] = vp[j, i]
        o[16] = row[AGE_MS] * 0.001
    return out, 0
