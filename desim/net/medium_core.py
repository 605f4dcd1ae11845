"""A frame's start on the medium, compiled (numba): its power at every device and the busy time it adds.

One pass over the frame's candidates instead of a dozen numpy calls on them (each about 1 us on the 60-200
candidates of a frame; issue 13). The float64 operations are those of the array code, element by element
and in the same order, so the results are identical. State arrays are over device indices
(desim.net.medium.Channel).
"""

import numba
import numpy as np


@numba.njit(cache=True)
def start_powers(rx_dbm, candidates, n_devices, db_to_neper, floor_mw):
    """(n_devices,) power (mW) of a frame at each device: 10^(rx_dbm / 10) at its candidates, 0 below
    floor_mw (not seen) and at every other device."""
    power_mw = np.zeros(n_devices)
    for i in range(len(candidates)):
        p = np.exp(rx_dbm[i] * db_to_neper)
        power_mw[candidates[i]] = 0.0 if p < floor_mw else p
    return power_mw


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
