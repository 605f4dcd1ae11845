"""A frame's start and end on a channel, compiled (numba): one pass each over the frames on the air
(desim.net.air) and the frame's candidates, instead of Python work per frame on lists of frames.

At a start: the frame takes a slot (frames that can no longer overlap give theirs back), its power at
its candidates, detection and lock (error-rate reception, desim.net.error_reception: preamble competition
and capture with the frames on the air), the busy time it adds (medium_core.account_busy) and the CCA
change (cca_core.add_frame). At an end: decoding with a table model (error_reception's compiled passes),
the receivers' state (half duplex, below sensitivity, out of range), the EIFS and CCA changes. The float
operations are those of the array code they replace, in the same order, so results are identical.
"""

import numba
import numpy as np

from desim.net import cca_core, error_reception, frames, medium_core
from desim.net.error_reception import (
    CAPTURE_WINDOW_S,
    HEADER_S,
    PREAMBLE_DETECTION_S,
    SIGNAL_START_S,
    decode_alone,
    decode_chunked,
    lock_pass,
)
from desim.net.frames import BELOW_SENSITIVITY, CHANNEL_INTERVAL, DELIVERED, HALF_DUPLEX, OUT_OF_RANGE
from desim.numba_cache import depends_on
from radio_models import compiled

depends_on(
    __file__,
    compiled.__file__,
    medium_core.__file__,
    cca_core.__file__,
    error_reception.__file__,
    frames.__file__,
)

# consts: the channel's numbers the passes take, as one array (Channel.consts)
NOISE_DBM, NOISE_MW, DETECT_DBM, DETECT_SNR_DB, CAPTURE_DB, CCA_MW, FLOOR_MW, DB_TO_NEPER = range(8)
TRACK_MW, PREAMBLE_MW, ENERGY_MW, EIFS_EXTRA_S = range(8, 12)
N_CONSTS = 12


@numba.njit(cache=True)
def _admit(times, ids, cand, power_mw, order, free, meta, horizon_s):
    """A free slot for a frame starting now (-1: none), after the live frames that ended by horizon_s give
    theirs back (their power rows cleared) if the oldest did (as a list kept in start order is pruned)."""
    live = meta[0]
    if live and times[order[0], 1] <= horizon_s:
        kept = _on_air(times, ids, order, live, horizon_s)
        for s in order[:live]:
            if times[s, 1] <= horizon_s:
                for i in range(ids[s, 2]):
                    power_mw[s, cand[s, i]] = 0.0
                free[meta[1]] = s
                meta[1] += 1
        order[: len(kept)] = kept
        meta[0] = len(kept)
    if meta[1] == 0:
        return -1
    meta[1] -= 1
    return free[meta[1]]


@numba.njit(cache=True)
def _on_air(times, ids, order, live, t_s):
    """The live slots (start order) of the frames still on the air at t_s."""
    out = np.empty(live, np.int64)
    k = 0
    for j in range(live):
        s = order[j]
        if times[s, 1] > t_s:
            out[k] = s
            k += 1
    return out[:k]


@numba.njit(cache=True)
def _release(slot, on_air, times, ids, cand, power_mw, flags, held, lock_tx, consts):
    """error_reception's lock release, per candidate of the frame in `slot` (`held`: locked on a frame on
    the air): whether its lock on an earlier frame ends now (preamble competition within
    PREAMBLE_DETECTION_S, capture within the preamble by the margin), those frames losing the candidate,
    and whether this frame competed with that frame's preamble."""
    n = ids[slot, 2]
    released, competed = np.zeros(n, np.bool_), np.zeros(n, np.bool_)
    margin_db, t_start_s = consts[CAPTURE_DB], times[slot, 0]
    own = cand[slot]
    lock_c = np.empty(n, np.int64)
    for i in range(n):
        lock_c[i] = lock_tx[own[i]]
    for o in on_air:
        age_s = t_start_s - times[o, 0]
        if age_s > PREAMBLE_DETECTION_S and (margin_db != margin_db or age_s > CAPTURE_WINDOW_S):
            continue
        for i in range(n):
            if not (held[i] and lock_c[i] == ids[o, 1]):
                continue
            d = own[i]
            old_mw, new_mw = power_mw[o, d], power_mw[slot, d]
            if age_s <= PREAMBLE_DETECTION_S:
                competed[i] = True
                others = 0.0
                for x in on_air:
                    if x != o:
                        others += power_mw[x, d]
                others_mw = consts[NOISE_MW] + others
                old_snr_db = 10.0 * np.log10(old_mw / (others_mw + new_mw))
                old_dbm = 10.0 * np.log10(old_mw)
                detected = old_dbm >= consts[DETECT_DBM] and old_snr_db >= consts[DETECT_SNR_DB]
                gives_up = new_mw > old_mw or not detected
            else:
                gives_up = new_mw >= old_mw * 10.0 ** (margin_db / 10.0)
            if gives_up:
                released[i] = True
                flags[o, 1, np.searchsorted(cand[o, : ids[o, 2]], d)] = False
    return released, competed


@numba.njit(cache=True)
def start_frame(times, ids, cand, power_mw, flags, order, free, meta, candidates, rx_dbm, sender, tx_id,
                t_start_s, t_end_s, horizon_s, error_rate, dev_f, lock_tx, air_until_s, consts, has_cca,
                sense_f, sense_i, sense_busy, watching, watch_all):  # fmt: skip
    """A frame starts: its slot (-1 and nothing done if none is free: the caller adds slots and calls
    again), its power at its candidates (0 below the floor: not seen), detection and lock with the frames
    on the air (error_rate), the busy time (dev_f rows busy_s, busy_until_s), the CCA change. Returns (slot,
    the channel's new latest end on the air, the watched devices that went idle -> busy)."""
    slot = _admit(times, ids, cand, power_mw, order, free, meta, horizon_s)
    if slot < 0:
        return slot, air_until_s, np.zeros(0, np.int64)
    n = len(candidates)
    times[slot, 0], times[slot, 1] = t_start_s, t_end_s
    ids[slot, 0], ids[slot, 1], ids[slot, 2] = sender, tx_id, n
    row = power_mw[slot]
    for i in range(n):
        d = candidates[i]
        cand[slot, i] = d
        p = np.exp(rx_dbm[i] * consts[DB_TO_NEPER])
        row[d] = 0.0 if p < consts[FLOOR_MW] else p
    if error_rate:
        on_air = _on_air(times, ids, order, meta[0], t_start_s)
        _lock_at_start(slot, on_air, times, ids, cand, power_mw, flags, rx_dbm, dev_f[2], lock_tx, consts)
    air_until_s = medium_core.account_busy(
        dev_f[0], dev_f[1], row, candidates, consts[CCA_MW], sender, t_start_s, t_end_s, air_until_s
    )
    order[meta[0]] = slot
    meta[0] += 1
    if not has_cca:
        return slot, air_until_s, np.zeros(0, np.int64)
    changed = cca_core.add_frame(
        sense_f[0], sense_i[0], sense_i[1], sense_i[2], sense_busy, sense_f[2], candidates, row, sender,
        consts[TRACK_MW], consts[PREAMBLE_MW], consts[ENERGY_MW], t_start_s, watching, watch_all,
    )  # fmt: skip
    return slot, air_until_s, changed


@numba.njit(cache=True)
def _lock_at_start(slot, on_air, times, ids, cand, power_mw, flags, rx_dbm, locked_until_s, lock_tx, consts):
    """error_reception.lock_at_start of the frame in `slot` with the frames on the air: its flags row."""
    n, t_start_s = ids[slot, 2], times[slot, 0]
    own = cand[slot, :n]
    k = len(on_air)
    released = competed = np.zeros(0, np.bool_)
    if k:
        margin_db = consts[CAPTURE_DB]
        window_s = (
            PREAMBLE_DETECTION_S if margin_db != margin_db else max(PREAMBLE_DETECTION_S, CAPTURE_WINDOW_S)
        )
        near = False
        for o in on_air:
            near |= t_start_s - times[o, 0] <= window_s
        if near:
            held = np.empty(n, np.bool_)
            any_held = False
            for i in range(n):
                held[i] = locked_until_s[own[i]] > t_start_s
                any_held |= held[i]
            if any_held:
                released, competed = _release(
                    slot, on_air, times, ids, cand, power_mw, flags, held, lock_tx, consts
                )
        if len(released) == 0:
            released, competed = np.zeros(n, np.bool_), np.zeros(n, np.bool_)
    others_mw = np.zeros((k, n))
    senders = np.empty(k, np.int64)
    for f in range(k):
        o = on_air[f]
        senders[f] = ids[o, 0]
        for i in range(n):
            others_mw[f, i] = power_mw[o, own[i]]
    out = lock_pass(
        rx_dbm, own, consts[NOISE_DBM], consts[NOISE_MW], consts[DETECT_DBM], consts[DETECT_SNR_DB],
        others_mw, senders, released, competed, locked_until_s, lock_tx, t_start_s, times[slot, 1],
        ids[slot, 1],
    )  # fmt: skip
    flags[slot, :, :n] = out


@numba.njit(cache=True)
def overlapping(times, order, meta, slot):
    """The live slots (start order) other than `slot` whose frames overlap its frame."""
    t_start_s, t_end_s = times[slot, 0], times[slot, 1]
    out = np.empty(meta[0], np.int64)
    k = 0
    for j in range(meta[0]):
        s = order[j]
        if s != slot and times[s, 0] < t_end_s and times[s, 1] > t_start_s:
            out[k] = s
            k += 1
    return out[:k]


@numba.njit(cache=True)
def end_frame(times, ids, cand, power_mw, flags, order, meta, slot, now_s, rx_dbm, mean_rx_dbm, header_bits,
              payload_bits, xp0, fp0, xp1, fp1, floor, stream, interval, cross, may_be_out_of_range,
              consts, has_cca, sense_f, sense_i, sense_busy, watching, watch_all):  # fmt: skip
    """A frame decoded by a table model ends (error_reception.decode_at_end's compiled passes, the
    overlapping frames from the air): its outcomes with the receivers' state (`finish_frame`), its lowest
    chunk SINR per candidate, the watched devices that went busy -> idle."""
    n = ids[slot, 2]
    locked, busy = flags[slot, 1, :n], flags[slot, 2, :n]
    over = overlapping(times, order, meta, slot)
    if len(over):
        t_start_s, t_end_s = times[slot, 0], times[slot, 1]
        starts, ends = np.empty(len(over)), np.empty(len(over))
        powers = np.zeros((len(over), n))
        for f in range(len(over)):
            o = over[f]
            starts[f], ends[f] = times[o, 0], times[o, 1]
            for i in range(n):
                powers[f, i] = power_mw[o, cand[slot, i]]
        rx_mw = np.empty(n)
        for i in range(n):
            rx_mw[i] = np.power(10.0, rx_dbm[i] / 10.0)
        outcome, worst_db = decode_chunked(
            t_start_s, t_end_s, t_start_s + SIGNAL_START_S, t_start_s + HEADER_S, starts, ends, powers, rx_mw,
            consts[NOISE_MW], rx_dbm, consts[NOISE_DBM], locked, busy, header_bits, payload_bits, xp0, fp0,
            xp1, fp1, floor, stream,
        )  # fmt: skip
    else:
        outcome, worst_db = decode_alone(
            rx_dbm, consts[NOISE_DBM], locked, busy, header_bits, payload_bits, xp0, fp0, xp1, fp1, floor,
            stream,
        )  # fmt: skip
    below = np.empty(n, np.bool_)
    for i in range(n):
        below[i] = not flags[slot, 0, i]
    changed = finish_frame(
        times, ids, cand, power_mw, flags, order, meta, slot, now_s, outcome, below, mean_rx_dbm, interval,
        cross, may_be_out_of_range, True, consts, has_cca, sense_f, sense_i, sense_busy, watching, watch_all,
    )  # fmt: skip
    return outcome, worst_db, changed


@numba.njit(cache=True)
def finish_frame(times, ids, cand, power_mw, flags, order, meta, slot, now_s, outcome, below, mean_rx_dbm,
                 interval, cross, may_be_out_of_range, error_rate, consts, has_cca, sense_f, sense_i,
                 sense_busy, watching, watch_all):  # fmt: skip
    """The receivers' state over a frame's decoded outcomes, in precedence order (desim.net.medium):
    `interval` (alternating receivers tuned away; empty: none), half duplex (the sender of an overlapping
    frame), `cross` (an alternating receiver sending on the other channel; empty: none), `below`
    sensitivity, out of range (infinite mean loss); then the EIFS of its locked receivers (error_rate) and
    the CCA change, both at the kernel's now_s. Returns the watched devices that went busy -> idle."""
    n = ids[slot, 2]
    own = cand[slot, :n]
    if len(interval):
        for i in range(n):
            if interval[i]:
                outcome[i] = CHANNEL_INTERVAL
    over = overlapping(times, order, meta, slot)
    for o in over:
        i = np.searchsorted(own, ids[o, 0])
        if i < n and own[i] == ids[o, 0]:
            outcome[i] = HALF_DUPLEX
    if len(cross):
        for i in range(n):
            if cross[i]:
                outcome[i] = HALF_DUPLEX
    for i in range(n):
        if below[i]:
            outcome[i] = BELOW_SENSITIVITY
        if may_be_out_of_range and not np.isfinite(mean_rx_dbm[i]):
            outcome[i] = OUT_OF_RANGE
    if not has_cca:
        return np.zeros(0, np.int64)
    if error_rate:
        cca_core.received(
            sense_f[3], own, flags[slot, 1, :n], outcome, DELIVERED, now_s + consts[EIFS_EXTRA_S]
        )
    return cca_core.remove_frame(
        sense_f[0], sense_i[0], sense_i[1], sense_i[2], sense_busy, sense_f[1], own, power_mw[slot],
        ids[slot, 0], consts[TRACK_MW], consts[PREAMBLE_MW], consts[ENERGY_MW], now_s, watching, watch_all,
    )  # fmt: skip
