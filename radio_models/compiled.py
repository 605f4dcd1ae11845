"""Compiled (numba) forms of the path-loss and fading models, for the medium's per-frame pass.

A path-loss model's `compiled` is (code, params) or None: `loss_db(code, params, distance_m)` then gives
what its `loss_db` gives, bit for bit (the same float64 operations in the same order, element by
element; radio_models.contract checks it). A fading model's `bands` (upper distance bounds of its bands
of constant law, nearest first) and `band_gains(counts, rng)` (the draws of `sample_gain` grouped by
band) let the medium draw a frame's gains in one call per band; `band_of` assigns the bands. One
compiled call instead of the dozen array operations of a model on a frame's 60-200 links (each ~1 us;
issue 13).
"""

import numba
import numpy as np

FREE_SPACE, LOG_DISTANCE, LOG_DISTANCE_BREAK, TWO_RAY, LOG_SLOPE, WINNER_B1 = range(6)
"""Codes of the compiled path-loss forms (their params: see each model's `compiled`)."""
MIN_DISTANCE_M = 1.0
"""Distances below 1 m are clamped to 1 m (radio_models.pathloss)."""


@numba.njit(cache=True)
def _loss_one_db(code, p, d):
    """Path loss (dB) at one horizontal distance d >= 1 m (equal antenna heights: the direct ray is d)."""
    if code == FREE_SPACE:  # p: 4 pi f / c
        return 20.0 * np.log10(d * p[0])
    if code == LOG_DISTANCE:  # p: PL(d0), 10 n, d0
        return p[0] + p[1] * np.log10(d / p[2])
    if code == LOG_DISTANCE_BREAK:  # p: PL(d0), 10 n, 10 n2, d0, breakpoint
        first = p[1] * np.log10(min(d, p[4]) / p[3])
        second = p[2] * np.log10(max(d, p[4]) / p[4])
        return p[0] + first + second
    if code == TWO_RAY:  # p: H^2, H, eps - 1, eps H^2, 2 pi / lambda, (4 pi / lambda)^2
        d2 = d * d
        d_ref = np.sqrt(d2 + p[0])
        r = np.sqrt(p[2] * d2 + p[3])
        gamma = (p[1] - r) / (p[1] + r)
        interference = (np.cos((d - d_ref) * p[4]) * 2.0 + gamma) * gamma + 1.0
        return np.log10(d2 * p[5] / interference) * 10.0
    if code == LOG_SLOPE:  # p: intercept, slope
        return p[0] + p[1] * np.log10(d)
    # WINNER_B1, p: breakpoint, near, far and floor intercepts
    log_d = np.log10(d)
    loss = 22.7 * log_d + p[1] if d <= p[0] else 40.0 * log_d + p[2]
    return max(loss, 20.0 * log_d + p[3])


@numba.njit(cache=True)
def loss_db(code, params, distance_m):
    """Path loss (dB) at each horizontal distance (1-d float64; below 1 m clamped to 1 m)."""
    out = np.empty(len(distance_m))
    for i in range(len(distance_m)):
        out[i] = _loss_one_db(code, params, max(distance_m[i], MIN_DISTANCE_M))
    return out


@numba.njit(cache=True)
def band_of(bounds, distance_m):
    """Each distance's band (the number of bounds it is not below: NaN falls in the last) and the count of
    distances in each of the len(bounds) + 1 bands."""
    band = np.empty(len(distance_m), np.int64)
    counts = np.zeros(len(bounds) + 1, np.int64)
    for i in range(len(distance_m)):
        b = 0
        for bound in bounds:
            b += not distance_m[i] < bound
        band[i] = b
        counts[b] += 1
    return band, counts


@numba.njit(cache=True)
def scatter_bands(gains, band, counts):
    """Gains grouped by band (band 0's first, each band's in element order) put back in element order."""
    start = np.zeros(len(counts), np.int64)
    for b in range(1, len(counts)):
        start[b] = start[b - 1] + counts[b - 1]
    out = np.empty(len(band))
    for i in range(len(band)):
        out[i] = gains[start[band[i]]]
        start[band[i]] += 1
    return out


@numba.njit(cache=True)
def _interp_one(x, xp, fp, left, right):
    """np.interp(x, xp, fp, left, right) for one x (xp strictly ascending, 2 points or more), as numpy
    computes it (its arr_interp: the interval holding x, an exact grid point's own value, slope
    (fp1 - fp0) / (xp1 - xp0) times the offset plus fp0)."""
    n = len(xp)
    if x != x:
        return x
    if x < xp[0]:
        return left
    if x > xp[n - 1]:
        return right
    if x == xp[n - 1]:
        return fp[n - 1]
    # the interval xp[lo] <= x < xp[lo + 1] (the one bisection finds): guessed as if xp were evenly spaced
    # (the tables are), then moved to it
    lo = min(max(int((x - xp[0]) * ((n - 1) / (xp[n - 1] - xp[0]))), 0), n - 2)
    while lo > 0 and xp[lo] > x:
        lo -= 1
    while lo < n - 2 and xp[lo + 1] <= x:
        lo += 1
    if xp[lo] == x:
        return fp[lo]
    slope = (fp[lo + 1] - fp[lo]) / (xp[lo + 1] - xp[lo])
    value = slope * (x - xp[lo]) + fp[lo]
    if value != value:
        value = slope * (x - xp[lo + 1]) + fp[lo + 1]
        if value != value and fp[lo] == fp[lo + 1]:
            value = fp[lo]
    return value


@numba.njit(cache=True)
def table_rows_success(sinr_db, bits, xp, fp, floor):
    """exp(bits[r] x g(sinr_db[r, c])) per element of the 2-d sinr_db, g = np.interp(., xp, fp, floor, 0)
    (radio_models.error_rate.Ns3TableErrorRate.chunk_success with a column of bits per row)."""
    rows, cols = sinr_db.shape
    out = np.empty((rows, cols))
    for r in range(rows):
        for c in range(cols):
            out[r, c] = np.exp(bits[r] * _interp_one(sinr_db[r, c], xp, fp, floor, 0.0))
    return out


@numba.njit(cache=True)
def table_frame_success(sinr_db, header_bits, payload_bits, xp0, fp0, xp1, fp1, floor):
    """exp(header_bits g0(s)) x exp(payload_bits g1(s)) per SINR s (g0: the base rate's table, g1: the data
    rate's; ErrorRateModel.frame_success of Ns3TableErrorRate)."""
    out = np.empty(len(sinr_db))
    for i in range(len(sinr_db)):
        s = sinr_db[i]
        header = np.exp(header_bits * _interp_one(s, xp0, fp0, floor, 0.0))
        out[i] = header * np.exp(payload_bits * _interp_one(s, xp1, fp1, floor, 0.0))
    return out
