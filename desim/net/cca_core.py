"""The per-frame update of a channel's CCA state, compiled (numba): one pass over a frame's candidates.

Array code on the 60-200 candidates of a frame costs about 1 us per numpy call, and the update takes
a few tens of them (35 us a frame); one compiled pass takes about 2 us (measured, issue 13). The
arithmetic is the same element by element (sums and differences of float64 in the same order), so the
results are identical to the array code's. State arrays are over device indices (desim.net.cca).
"""

import numba
import numpy as np


@numba.njit(cache=True)
def _watched(changed, watching, watch_all):
    """The changed devices the listener watches, in order: all, or those `watching` marks (beyond it: not)."""
    if watch_all:
        return changed
    k = 0
    for j in range(len(changed)):
        d = changed[j]
        if d < len(watching) and watching[d]:
            changed[k] = d
            k += 1
    return changed[:k]


@numba.njit(cache=True)
def add_frame(
    power_mw, on_air, detected, sending, busy, busy_since_s, candidates, frame_mw, sender, track_mw,
    preamble_mw, energy_mw, t_s, watching, watch_all,
):  # fmt: skip
    """A frame starts at t_s: its candidates whose power reaches track_mw add it to their sums. Returns the
    devices that went idle -> busy (marked busy since t_s here) and are watched (`_watched`)."""
    sending[sender] += 1
    n = len(candidates)
    changed = np.empty(n + 1, np.int64)
    m = 0
    for i in range(n):
        d = candidates[i]
        p = frame_mw[d]
        if p < track_mw:
            continue
        power_mw[d] += p
        on_air[d] += 1
        detected[d] += p >= preamble_mw
        if not busy[d] and (detected[d] > 0 or power_mw[d] >= energy_mw):
            changed[m] = d
            m += 1
    if not busy[sender]:  # a device sending senses its medium busy
        changed[m] = sender
        m += 1
    for j in range(m):
        busy[changed[j]] = True
        busy_since_s[changed[j]] = t_s
    return _watched(changed[:m], watching, watch_all)


@numba.njit(cache=True)
def remove_frame(
    power_mw, on_air, detected, sending, busy, idle_since_s, candidates, frame_mw, sender, track_mw,
    preamble_mw, energy_mw, t_s, watching, watch_all,
):  # fmt: skip
    """A frame ends at t_s: the candidates it was added at (`add_frame`: the same powers, as frame_mw is
    kept unchanged) take it off their sums (a sum with no frame left is reset to 0, no float residue).
    Returns the devices that went busy -> idle (marked idle since t_s here) and are watched (`_watched`)."""
    sending[sender] -= 1
    n = len(candidates)
    changed = np.empty(n + 1, np.int64)
    m = 0
    for i in range(n):
        d = candidates[i]
        p = frame_mw[d]
        if p < track_mw:
            continue
        on_air[d] -= 1
        power_mw[d] = 0.0 if on_air[d] == 0 else power_mw[d] - p
        detected[d] -= p >= preamble_mw
        if busy[d] and not (detected[d] > 0 or power_mw[d] >= energy_mw or sending[d] > 0):
            changed[m] = d
            m += 1
    if busy[sender] and not (sending[sender] > 0 or detected[sender] > 0 or power_mw[sender] >= energy_mw):
        changed[m] = sender
        m += 1
    for j in range(m):
        busy[changed[j]] = False
        idle_since_s[changed[j]] = t_s
    return _watched(changed[:m], watching, watch_all)


@numba.njit(cache=True)
def received(eifs_until_s, candidates, locked, outcome, delivered, eifs_s):
    """A frame's locked receptions ended: the candidates that decoded it (outcome `delivered`) clear their
    EIFS, the others wait until eifs_s."""
    for i in range(len(candidates)):
        if locked[i]:
            eifs_until_s[candidates[i]] = 0.0 if outcome[i] == delivered else eifs_s
