"""A frame's start on the medium, compiled (numba): its candidates and their distances, their received
power and the busy time it adds.

One pass over the frame's candidates instead of a dozen numpy calls on them (each about 1 us on the 60-200
candidates of a frame; issue 13). The float64 operations are those of the array code, element by element
and in the same order, so the results are identical (the complex modulus as numpy's SIMD loop computes
it, with a fused multiply-add). State arrays are over device indices (desim.net.medium.Channel).
"""

import math

import numba
import numpy as np

from desim.numba_cache import depends_on
from radio_models import compiled

depends_on(__file__, compiled.__file__)

MIN_GAIN = 1e-30
"""Fading gains are floored here before taking dB (-300 dB)."""


@numba.njit(cache=True, fastmath={"contract"})
def _modulus(re, im):
    """|re + i im| as numpy's complex absolute: larger * sqrt((smaller / larger)^2 + 1), the square and
    the addition fused (numpy's SIMD loop on FMA machines; contraction gives the same fma elsewhere)."""
    re, im = abs(re), abs(im)
    if re == np.inf or im == np.inf:
        return np.inf
    if re != re or im != im:
        return np.nan
    larger, smaller = max(re, im), min(re, im)
    ratio = 0.0 if larger == 0.0 or smaller == np.inf else smaller / larger
    return math.sqrt(ratio * ratio + 1.0) * larger


@numba.njit(cache=True)
def candidates(z0_m, v, half_a, stop_s, dt_s, rows, slot, tx_z, range_m, index):
    """A frame's candidate receivers and their distances: of the listeners' `rows` (their motion z0 + v tau
    + half_a tau^2, tau = min(dt_s, stop_s), as desim.geometry.Motion), those other than the sender's row
    `slot` (-1: the sender is not a listener, at tx_z) within range_m, as device indices (`index`)."""
    if slot >= 0:
        tau = min(dt_s, stop_s[slot])
        tx_z = (half_a[slot] * tau + v[slot]) * tau + z0_m[slot]
    n = len(rows)
    cand = np.empty(n, np.int64)
    distance_m = np.empty(n)
    k = 0
    for j in range(n):
        r = rows[j]
        if r == slot:
            continue
        tau = min(dt_s, stop_s[r])
        re = (half_a[r].real * tau + v[r].real) * tau + z0_m[r].real - tx_z.real
        im = (half_a[r].imag * tau + v[r].imag) * tau + z0_m[r].imag - tx_z.imag
        d = _modulus(re, im)
        if d <= range_m:
            cand[k], distance_m[k] = index[r], d
            k += 1
    return cand[:k], distance_m[:k]


@numba.njit(cache=True)
def frame_links(
    z0_m, v, half_a, stop_s, dt_s, rows, slot, tx_z, range_m, index, pathloss, pathloss_params, shadowing,
    sigma_db, fading, fading_bounds, fading_shapes, stream, power_dbm,
):  # fmt: skip
    """A frame's links in one pass: its candidates and distances (`candidates`), the models' losses and
    draws (radio_models.compiled: path loss, then shadowing, then fading, from the channel's `stream`), the
    mean and faded power (`link_powers`). Returns the candidates and a (3, k) array of distance, mean and
    faded power (one array out of compiled code instead of three)."""
    cand, distance_m = candidates(z0_m, v, half_a, stop_s, dt_s, rows, slot, tx_z, range_m, index)
    links = np.empty((3, len(cand)))
    links[0] = distance_m
    loss_db = compiled.loss_db(pathloss, pathloss_params, distance_m)
    shadow_db = compiled.shadowing_db(shadowing, sigma_db, len(cand), stream)
    gain = compiled.fading_gains(fading, fading_bounds, fading_shapes, distance_m, stream)
    link_powers(power_dbm, loss_db, shadow_db, gain, links[1], links[2])
    return cand, links


@numba.njit(cache=True)
def link_powers(power_dbm, loss_db, shadow_db, gain, mean_rx_dbm, rx_dbm):
    """Mean received power (power - loss - shadowing) and faded power (+ 10 log10 of the floored gain) per
    candidate, written into mean_rx_dbm and rx_dbm."""
    for i in range(len(loss_db)):
        mean_rx_dbm[i] = (power_dbm - loss_db[i]) - shadow_db[i]
        rx_dbm[i] = np.log10(max(gain[i], MIN_GAIN)) * 10.0 + mean_rx_dbm[i]


@numba.njit(cache=True)
def account_busy(busy_s, busy_until_s, power_mw, candidates, cca_mw, sender, t_start_s, t_end_s, air_until_s):
    """Channel busy time per device, the exact union of the frames it senses (its power at or above cca_mw,
    or its own), added in start order. Returns the channel's new latest end of a frame on the air."""
    alone = air_until_s <= t_start_s  # nothing else on the air: no device is busy past the start
    duration_s = t_end_s - t_start_s
    for i in range(len(candidates)):
        d = candidates[i]
        if not power_mw[d] >= cca_mw:
            continue
        if alone:
            busy_s[d] += duration_s
            busy_until_s[d] = t_end_s
        else:  # newly busy: from max(start, until) to max(end, until) (0 if it was busy past the end)
            until = busy_until_s[d]
            later = max(until, t_end_s)
            busy_s[d] += later - max(until, t_start_s)
            busy_until_s[d] = later
    until = busy_until_s[sender]  # the sender is busy too
    busy_s[sender] += max(t_end_s - max(t_start_s, until), 0.0)
    busy_until_s[sender] = max(until, t_end_s)
    return max(air_until_s, t_end_s)
