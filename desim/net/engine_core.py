"""One DSRC channel's access, frames and frame ends in compiled code (numba): the events of desim.net.edca
(a countdown's expiry) and of desim.net.medium (a frame's end) kept in the engine's own heap and processed
in the order the SimPy kernel would process them (time, priority, then the kernel's event id, shared).

State (`EngineType`, one struct so that a call takes one argument for it): per (device, EDCA function)
the backoff counter, the instant its AIFS counts from and a generation (an outdated expiry is skipped), a
FIFO ring of queued frames; the backoff pools; the heap; and, bound from Python, the channel's air
(desim.net.air), CCA rows, per-device arrays, model inputs and the listeners of the World step; the
journal of quiet frames (their end needs no Python: ChannelEngine.enqueue says which); a plan of BSMs
(`plan`: each instant an event of the engine's own, its frames enqueued there, as the BSM schedule's
handler would, with message ids from the run's counter cell). Every
step is EdcaMac's / Medium's in their order, with the same arithmetic and draws from the same streams
(the MAC's for backoffs, the channel's for the models), so results are identical (desim.net.engine).
Continuous access only (no IEEE 1609.4 alternating devices).
"""

import numba
import numpy as np
from numba.core import types
from numba.experimental import structref
from numba.np.random import random_methods

from desim.kernel import env
from desim.kernel.env import Priority
from desim.net import air_core, cca_core, edca, error_reception, medium_core
from desim.net.edca import OWN_FRAME_LAG_US
from desim.numba_cache import depends_on
from radio_models import compiled
from radio_models.error_rate import SIGNAL_BITS
from radio_models.mac80211p import SLOT_US, VULNERABLE_US

depends_on(
    __file__, compiled.__file__, air_core.__file__, medium_core.__file__, cca_core.__file__,
    error_reception.__file__, edca.__file__, env.__file__,
)  # fmt: skip
"""Callees in other files, and the constants taken from edca and the kernel (compiled in as values)."""

SEND, DELIVER = int(Priority.SEND), int(Priority.DELIVER)
"""The kernel's priorities of an expiry and of a frame's end."""
ACCESS, END, PLANNED = 0, 1, 2
"""Event kinds: a (device, function, generation) countdown reaches 0; the frame of an air slot ends; an
instant of the plan comes (`plan`)."""
NO_REF = -(2**62)
"""ref_us of a function that is not counting down (frozen, or no backoff pending)."""
QUEUED, SENT, DROPPED = range(3)
"""What `enqueue` did with a frame."""
DONE, NEED_SLOTS, PLAN_RETURN, PLAN_STOP = -1, -2, -3, -4
"""`advance` without an ended frame: nothing left before the bound; the air needs free slots first; a
plan's instant was served and Python has something to do (its last one, or frames dropped at a full
queue: `drops`); a plan's instant came after the World changed (not served)."""
HEADER_BITS = float(SIGNAL_BITS)
H_PRIORITY, H_EID, H_KIND, H_A, H_B, H_GEN = range(6)
"""Columns of the heap's integer part (its times are `ht`)."""
# ints: the struct's integer scalars
I_FIRST_BOUNDARY, I_QUEUE_LIMIT, I_TX_ID, I_LINKS, I_HEAP_N, I_CLEARED, I_OUT_OF_RANGE = range(7)
I_PATHLOSS, I_SHADOWING, I_FADING, I_JOURNAL_FRAMES, I_JOURNAL_CANDIDATES = range(7, 12)
I_PLAN_INSTANTS, I_PLAN_STAMP, I_WORLD_STAMP, I_DROPS, I_SERVE_NOW = range(12, 17)
N_INTS = 17
# reals: the struct's float scalars
R_TX_POWER, R_MAX_DURATION, R_AIR_UNTIL, R_RANGE, R_T0, R_FLOOR, R_SIGMA = range(7)
N_REALS = 7


@structref.register
class EngineType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class EngineState(structref.StructRefProxy):
    """The engine's state (module docstring), made by `make` (desim.net.engine.ChannelEngine)."""


FIELDS = (
    "ints", "reals",
    # EDCA, per (device, function) (functions highest priority first); grown here
    "counter", "ref_us", "generation", "aifs_us", "cw", "queue", "q_head", "q_len", "queued", "watching",
    "pool", "pool_next", "mac_stream",
    # frames queued, per frame slot: payload bits, duration (s), quiet; frame slots cleared with a departed
    # device
    "frame_f", "quiet", "cleared",
    # the heap
    "ht", "hi",
    # bound from Python (bind): devices, channel, CCA, air
    "present", "device_power", "dev_f", "lock_tx", "sense_f", "sense_i", "sense_busy", "consts",
    "air_times", "air_ids", "air_cand", "air_power", "air_flags", "air_order", "air_free", "air_meta",
    "air_links", "air_outcome",
    # models (radio_models.compiled) and the decoding tables
    "pathloss_params", "fading_bounds", "fading_shapes", "stream", "xp0", "fp0", "xp1", "fp1",
    # listeners over the current World step (bind_listeners)
    "z0_m", "v", "half_a", "stop_s", "rows", "index", "row_of",
    # the journal of quiet frames (`_journal`); `seq` is one cell shared by a medium's engines
    "seq", "j_frames", "j_times", "j_cand", "j_outcome", "j_links",
    # a plan (`plan`): per BSM (device, function, frame slot) and (payload bits, duration s), per instant
    # its first BSM and time; the message id counter cell, the ids and times given per frame slot, and
    # the BSMs of the last instant dropped at a full queue
    "p_bsm", "p_f", "p_first", "p_t", "msg_next", "frame_msg", "frame_t", "drops",
)  # fmt: skip
structref.define_proxy(EngineState, EngineType, list(FIELDS))


@numba.njit(cache=True)
def make(ints, reals, aifs_us, cw, mac_stream, pathloss_params, fading_bounds, fading_shapes, stream, xp0,
         fp0, xp1, fp1, queue_limit, n_functions, backoff_block, seq):  # fmt: skip
    """A new engine (no devices yet: `grow` and `bind` before use); backoffs drawn backoff_block at a time;
    `seq`: the (1,) int64 cell numbering the quiet frames of all engines of the medium in end order."""
    pool, pool_next = np.zeros((n_functions, backoff_block), np.int64), np.full(n_functions, backoff_block)
    c1, z1, b1 = np.zeros(1, np.complex128), np.zeros(1), np.zeros(1, np.bool_)
    i1 = np.zeros(1, np.int64)
    return EngineState(
        ints, reals, np.zeros((0, n_functions), np.int64), np.zeros((0, n_functions), np.int64),
        np.zeros((0, n_functions), np.int64), aifs_us, cw, np.zeros((0, n_functions, queue_limit), np.int64),
        np.zeros((0, n_functions), np.int64), np.zeros((0, n_functions), np.int64), np.zeros(0, np.int64),
        np.zeros(0, np.bool_), pool, pool_next, mac_stream, np.zeros((0, 2)), np.zeros(0, np.bool_),
        np.zeros(0, np.int64), np.zeros(64), np.zeros((64, 6), np.int64),
        b1, z1, np.zeros((3, 1)), i1, np.zeros((4, 1)), np.zeros((3, 1), np.int32), b1, z1,
        np.zeros((1, 2)), np.zeros((1, 3), np.int64), np.zeros((1, 1), np.int64), np.zeros((1, 1)),
        np.zeros((1, 3, 1), np.bool_), i1, i1, np.zeros(2, np.int64), np.zeros((1, 4, 1)),
        np.zeros((1, 1), np.int8),
        pathloss_params, fading_bounds, fading_shapes, stream, xp0, fp0, xp1, fp1,
        c1, c1, c1, z1, i1, i1, i1,
        seq, np.zeros((64, 3), np.int64), np.zeros((64, 2)), np.zeros(1024, np.int64),
        np.zeros(1024, np.int8), np.zeros((3, 1024)),
        np.zeros((0, 3), np.int64), np.zeros((0, 2)), np.zeros(1, np.int64), z1, i1, np.zeros(0, np.int64),
        np.zeros(0), np.zeros(0, np.int64),
    )  # fmt: skip


@numba.njit(cache=True)
def grow(st, n_devices, n_frames):
    """Room for n_devices devices and frame slots below n_frames (new devices: no backoff, empty queues)."""
    d0, f = st.counter.shape
    if n_devices > d0:
        n = max(n_devices, 2 * d0)
        counter, ref_us = np.full((n, f), -1, np.int64), np.full((n, f), NO_REF, np.int64)
        generation = np.zeros((n, f), np.int64)
        queue = np.zeros((n, f, st.queue.shape[2]), np.int64)
        q_head, q_len = np.zeros((n, f), np.int64), np.zeros((n, f), np.int64)
        queued, watching = np.zeros(n, np.int64), np.zeros(n, np.bool_)
        counter[:d0], ref_us[:d0], generation[:d0] = st.counter, st.ref_us, st.generation
        queue[:d0], q_head[:d0], q_len[:d0] = st.queue, st.q_head, st.q_len
        queued[:d0], watching[:d0] = st.queued, st.watching
        st.counter, st.ref_us, st.generation, st.queue = counter, ref_us, generation, queue
        st.q_head, st.q_len, st.queued, st.watching = q_head, q_len, queued, watching
    k = len(st.frame_f)
    if n_frames > k:
        n = max(n_frames, 2 * k)
        frame_f, quiet, cleared = np.zeros((n, 2)), np.zeros(n, np.bool_), np.zeros(n, np.int64)
        frame_f[:k], quiet[:k], cleared[:k] = st.frame_f, st.quiet, st.cleared
        st.frame_f, st.quiet, st.cleared = frame_f, quiet, cleared
        frame_msg, frame_t = np.zeros(n, np.int64), np.zeros(n)
        frame_msg[:k], frame_t[:k] = st.frame_msg, st.frame_t
        st.frame_msg, st.frame_t = frame_msg, frame_t


@numba.njit(cache=True)
def bind(st, present, device_power, dev_f, lock_tx, sense_f, sense_i, sense_busy, consts, air_times, air_ids,
         air_cand, air_power, air_flags, air_order, air_free, air_meta, air_links, air_outcome):  # fmt: skip
    """The arrays Python owns (and reallocates as devices or frames on the air grow)."""
    st.present, st.device_power, st.dev_f, st.lock_tx = present, device_power, dev_f, lock_tx
    st.sense_f, st.sense_i, st.sense_busy, st.consts = sense_f, sense_i, sense_busy, consts
    st.air_times, st.air_ids, st.air_cand, st.air_power, st.air_flags = (
        air_times,
        air_ids,
        air_cand,
        air_power,
        air_flags,
    )
    st.air_order, st.air_free, st.air_meta, st.air_links, st.air_outcome = (
        air_order,
        air_free,
        air_meta,
        air_links,
        air_outcome,
    )


@numba.njit(cache=True)
def bind_listeners(st, z0_m, v, half_a, stop_s, t0_s, rows, index, row_of):
    """The listeners of the current World step (desim.net.listeners.Listeners; row_of: device -> row, -1)."""
    st.z0_m, st.v, st.half_a, st.stop_s = z0_m, v, half_a, stop_s
    st.rows, st.index, st.row_of = rows, index, row_of
    st.reals[R_T0] = t0_s


@numba.njit(cache=True)
def cleared(st):
    """The frame slots of queues cleared since the last call (a departed device's, `_expire`)."""
    out = st.cleared[: st.ints[I_CLEARED]].copy()
    st.ints[I_CLEARED] = 0
    return out


@numba.njit(cache=True)
def _quantized(t_s):
    return round(t_s / 1e-6) * 1e-6


@numba.njit(cache=True)
def _us(t_s):
    return round(t_s * 1e6)


# --- the heap: (t, priority, eid) ascending ------------------------------------------------------------


@compiled.leaf
def _less(ht, hi, i, j):
    if ht[i] != ht[j]:
        return ht[i] < ht[j]
    if hi[i, H_PRIORITY] != hi[j, H_PRIORITY]:
        return hi[i, H_PRIORITY] < hi[j, H_PRIORITY]
    return hi[i, H_EID] < hi[j, H_EID]


@compiled.leaf
def _swap(ht, hi, i, j):
    ht[i], ht[j] = ht[j], ht[i]
    for c in range(6):
        hi[i, c], hi[j, c] = hi[j, c], hi[i, c]


@numba.njit(cache=True)
def _push(st, now, t_s, priority, eid, kind, a, b, gen):
    """Schedule as Kernel.at(t_s, priority) at `now` does: at now + max(quantized(t_s) - now, 0)."""
    n = st.ints[I_HEAP_N]
    if n == len(st.ht):
        ht, hi = np.zeros(2 * n), np.zeros((2 * n, 6), np.int64)
        ht[:n], hi[:n] = st.ht, st.hi
        st.ht, st.hi = ht, hi
    ht, hi = st.ht, st.hi
    ht[n] = now + max(_quantized(t_s) - now, 0.0)
    hi[n, H_PRIORITY], hi[n, H_EID], hi[n, H_KIND] = priority, eid, kind
    hi[n, H_A], hi[n, H_B], hi[n, H_GEN] = a, b, gen
    st.ints[I_HEAP_N] = n + 1
    while n > 0:
        parent = (n - 1) // 2
        if not _less(ht, hi, n, parent):
            break
        _swap(ht, hi, n, parent)
        n = parent


@numba.njit(cache=True)
def _pop(st):
    """Move the first event to the end of the heap (it stays readable there); returns that index."""
    ht, hi = st.ht, st.hi
    n = st.ints[I_HEAP_N] - 1
    st.ints[I_HEAP_N] = n
    _swap(ht, hi, 0, n)
    i = 0
    while True:
        left, right, least = 2 * i + 1, 2 * i + 2, i
        if left < n and _less(ht, hi, left, least):
            least = left
        if right < n and _less(ht, hi, right, least):
            least = right
        if least == i:
            return n
        _swap(ht, hi, i, least)
        i = least


@numba.njit(cache=True)
def head(st):
    """(t, priority, eid) of the next event (t = inf: none)."""
    if st.ints[I_HEAP_N] == 0:
        return np.inf, 0, 0
    return st.ht[0], st.hi[0, H_PRIORITY], st.hi[0, H_EID]


# --- what the CCA says (desim.net.cca.ChannelSense) ----------------------------------------------------


@numba.njit(cache=True)
def _sensed_idle_since_s(st, d, t_s, vulnerable_s):
    """ChannelSense.sensed_idle_since_s (NaN: None, busy)."""
    if not st.sense_busy[d]:
        return st.sense_f[1, d]
    if not st.sense_i[2, d] and t_s - st.sense_f[2, d] < vulnerable_s:
        return st.sense_f[1, d]
    return np.nan


@numba.njit(cache=True)
def _aifs_from_s(st, d, idle_s):
    return max(idle_s, st.sense_f[3, d])


# --- EDCA (desim.net.edca.EdcaMac, continuous access) ----------------------------------------------------


@numba.njit(cache=True)
def _counting(st, d, f):
    return st.counter[d, f] >= 0 and st.ref_us[d, f] != NO_REF


@numba.njit(cache=True)
def _expiry_us(st, d, f):
    return st.ref_us[d, f] + st.aifs_us[f] + st.counter[d, f] * SLOT_US


@numba.njit(cache=True)
def _decrements_before(st, d, f, until_us):
    t0_us = st.ref_us[d, f] + st.aifs_us[f]
    passed = 0 if until_us <= t0_us else (until_us - t0_us - 1) // SLOT_US + 1
    return min(max(passed - st.ints[I_FIRST_BOUNDARY], 0), st.counter[d, f])


@numba.njit(cache=True)
def _draw(st, d, f):
    """EdcaMac._draw: a counter from the function's pool (refilled a block at a time from the MAC's stream
    as rng.integers(0, cw, BACKOFF_BLOCK, endpoint=True) draws them), frozen until counted from an idle."""
    if st.pool_next[f] == st.pool.shape[1]:
        bits = compiled._bit_generator(st.mac_stream)
        st.pool[f] = random_methods.random_bounded_uint64_fill(
            bits, np.int64(0), np.int64(st.cw[f]), st.pool.shape[1], np.int64
        )
        st.pool_next[f] = 0
    st.counter[d, f] = st.pool[f, st.pool_next[f]]
    st.pool_next[f] += 1
    st.ref_us[d, f] = NO_REF
    st.generation[d, f] += 1
    st.watching[d] = True


@numba.njit(cache=True)
def _freeze(st, d, f, t_us, lag_us):
    """EdcaMac._freeze: busy from t_us, sensed lag_us later: keep the decrements made before that."""
    if _expiry_us(st, d, f) < t_us + lag_us:
        return  # it decides to send before it senses the frame: same-slot collision
    st.counter[d, f] -= _decrements_before(st, d, f, t_us + lag_us)
    st.ref_us[d, f] = NO_REF
    st.generation[d, f] += 1


@numba.njit(cache=True)
def _count_from(st, d, f, ref_us, now, eid):
    """EdcaMac._count_from: the countdown with AIFS from ref_us, one event at its expiry. Returns the next
    eid."""
    st.ref_us[d, f] = ref_us
    st.generation[d, f] += 1
    _push(st, now, _expiry_us(st, d, f) / 1e6, SEND, eid, ACCESS, d, f, st.generation[d, f])
    return eid + 1


@numba.njit(cache=True)
def _count_sensed(st, d, f, floor_us, now, eid):
    """EdcaMac._count_sensed."""
    idle_s = _sensed_idle_since_s(st, d, now, VULNERABLE_US / 1e6)
    if idle_s != idle_s:
        return eid
    eid = _count_from(st, d, f, max(_us(_aifs_from_s(st, d, idle_s)), floor_us), now, eid)
    if st.sense_busy[d] and _counting(st, d, f):  # a frame it cannot sense yet
        _freeze(st, d, f, _us(st.sense_f[2, d]), VULNERABLE_US)
    return eid


@numba.njit(cache=True)
def _on_busy(st, devices, t_s):
    for d in devices:
        for f in range(st.counter.shape[1]):
            if _counting(st, d, f):
                _freeze(st, d, f, _us(t_s), VULNERABLE_US)


@numba.njit(cache=True)
def _on_idle(st, devices, t_s, now, eid):
    for d in devices:
        for f in range(st.counter.shape[1]):
            if st.counter[d, f] >= 0 and st.ref_us[d, f] == NO_REF:
                eid = _count_from(st, d, f, _us(_aifs_from_s(st, d, t_s)), now, eid)
    return eid


@numba.njit(cache=True)
def _take_head(st, d, f):
    """Dequeue the function's head frame slot."""
    fs = st.queue[d, f, st.q_head[d, f]]
    st.q_head[d, f] = (st.q_head[d, f] + 1) % st.queue.shape[2]
    st.q_len[d, f] -= 1
    st.queued[d] -= 1
    return fs


@numba.njit(cache=True)
def _expire(st, d, f, generation, now, eid):
    """EdcaMac._expire: of the device's functions due now, the highest with a frame sends (none if the
    device sent in this slot already); the other due ones with frames draw again, the empty ones end. A
    device that left drops its queues (their frame slots listed in `cleared`)."""
    if generation != st.generation[d, f]:
        return eid
    now_us = _us(now)
    if not st.present[d]:
        for g in range(st.counter.shape[1]):
            while st.q_len[d, g]:
                st.cleared[st.ints[I_CLEARED]] = _take_head(st, d, g)
                st.ints[I_CLEARED] += 1
    winner = -1
    sending = st.sense_i[2, d] > 0
    for g in range(st.counter.shape[1]):
        if not (_counting(st, d, g) and _expiry_us(st, d, g) == now_us):
            continue
        st.counter[d, g], st.ref_us[d, g] = -1, NO_REF
        st.generation[d, g] += 1
        if st.q_len[d, g] == 0:
            continue
        if winner < 0 and not sending:
            winner = g
        else:
            _draw(st, d, g)
    watched = False
    for g in range(st.counter.shape[1]):
        watched |= st.counter[d, g] >= 0
    st.watching[d] = watched
    if winner >= 0:
        eid = _send(st, d, winner, now, eid)
    return eid


@numba.njit(cache=True)
def _send(st, d, f, now, eid):
    """EdcaMac._send: the function's head frame on the air now, its post-transmission backoff drawn, the
    device's other countdowns frozen."""
    fs = _take_head(st, d, f)
    _draw(st, d, f)
    now_us = _us(now)
    for g in range(st.counter.shape[1]):
        if g != f and _counting(st, d, g):
            _freeze(st, d, g, now_us, OWN_FRAME_LAG_US)
    return _start(st, d, fs, now, eid)


@numba.njit(cache=True)
def _start(st, sender, fs, now, eid):
    """Medium.start: the frame's links (medium_core.frame_links), its slot, lock, busy time and CCA change
    (air_core.start_frame), the MAC's busy transitions and the end event."""
    power_dbm = st.device_power[sender]
    if power_dbm != power_dbm:  # NaN: the channel's configured power
        power_dbm = st.reals[R_TX_POWER]
    row = st.row_of[sender] if sender < len(st.row_of) else -1
    if row < 0:
        raise RuntimeError("channel engine: a frame from a device that is not listening on its channel")
    cand, links = medium_core.frame_links(
        st.z0_m, st.v, st.half_a, st.stop_s, max(now - st.reals[R_T0], 0.0), st.rows, row, 0j,
        st.reals[R_RANGE], st.index, st.ints[I_PATHLOSS], st.pathloss_params, st.ints[I_SHADOWING],
        st.reals[R_SIGMA], st.ints[I_FADING], st.fading_bounds, st.fading_shapes, st.stream, power_dbm,
    )  # fmt: skip
    duration_s = st.frame_f[fs, 1]
    t_end_s = now + duration_s
    if duration_s > st.reals[R_MAX_DURATION]:
        st.reals[R_MAX_DURATION] = duration_s
    tx_id = st.ints[I_TX_ID]
    slot, st.reals[R_AIR_UNTIL], changed = air_core.start_frame(
        st.air_times, st.air_ids, st.air_cand, st.air_power, st.air_flags, st.air_order, st.air_free,
        st.air_meta, cand, links[2], sender, tx_id, now, t_end_s, now - st.reals[R_MAX_DURATION], True,
        st.dev_f, st.lock_tx, st.reals[R_AIR_UNTIL], st.consts, True, st.sense_f, st.sense_i, st.sense_busy,
        st.watching, False,
    )  # fmt: skip
    if slot < 0:
        raise RuntimeError("channel engine: no free slot on the air")
    st.ints[I_TX_ID] = tx_id + 1
    st.ints[I_LINKS] += len(cand)
    st.air_links[slot, :3, : len(cand)] = links
    _on_busy(st, changed, now)
    _push(st, now, t_end_s, DELIVER, eid, END, slot, fs, 0)
    return eid + 1


@numba.njit(cache=True)
def _end(st, slot, fs, now, eid):
    """Medium._end of a frame decoded by the table model (air_core.end_frame; continuous access: no
    channel interval, no half duplex across channels), its outcomes and SINRs kept in the air's rows, then
    the MAC's idle transitions."""
    n = st.air_ids[slot, 2]
    no = np.zeros(0, np.bool_)
    outcome, worst_db, changed = air_core.end_frame(
        st.air_times, st.air_ids, st.air_cand, st.air_power, st.air_flags, st.air_order, st.air_meta, slot,
        now, st.air_links[slot, 2, :n], st.air_links[slot, 1, :n], HEADER_BITS, st.frame_f[fs, 0], st.xp0,
        st.fp0, st.xp1, st.fp1, st.reals[R_FLOOR], st.stream, no, no, st.ints[I_OUT_OF_RANGE] != 0, st.consts,
        True, st.sense_f, st.sense_i, st.sense_busy, st.watching, False,
    )  # fmt: skip
    st.air_outcome[slot, :n] = outcome
    st.air_links[slot, 3, :n] = worst_db
    return _on_idle(st, changed, now, now, eid)


@numba.njit(cache=True)
def _journal(st, slot, fs):
    """Keep what Aired holds of the quiet frame that ended in air slot `slot` (frame slot fs, its number
    in end order from the shared `seq`), for `journal`."""
    j, c, n = st.ints[I_JOURNAL_FRAMES], st.ints[I_JOURNAL_CANDIDATES], st.air_ids[slot, 2]
    if j == len(st.j_frames):
        frames, times = np.zeros((2 * j, 3), np.int64), np.zeros((2 * j, 2))
        frames[:j], times[:j] = st.j_frames, st.j_times
        st.j_frames, st.j_times = frames, times
    if c + n > len(st.j_cand):
        size = max(2 * len(st.j_cand), c + n)
        cand, outcome, links = np.zeros(size, np.int64), np.zeros(size, np.int8), np.zeros((3, size))
        cand[:c], outcome[:c], links[:, :c] = st.j_cand[:c], st.j_outcome[:c], st.j_links[:, :c]
        st.j_cand, st.j_outcome, st.j_links = cand, outcome, links
    st.j_frames[j, 0], st.j_frames[j, 1], st.j_frames[j, 2] = fs, n, st.seq[0]
    st.seq[0] += 1
    st.j_times[j, 0], st.j_times[j, 1] = st.air_times[slot, 0], st.air_times[slot, 1]
    st.j_cand[c : c + n] = st.air_cand[slot, :n]
    st.j_outcome[c : c + n] = st.air_outcome[slot, :n]
    st.j_links[0, c : c + n] = st.air_links[slot, 0, :n]  # distance
    st.j_links[1, c : c + n] = st.air_links[slot, 2, :n]  # received power (fading included)
    st.j_links[2, c : c + n] = st.air_links[slot, 3, :n]  # SINR
    st.ints[I_JOURNAL_FRAMES], st.ints[I_JOURNAL_CANDIDATES] = j + 1, c + n


# --- the calls from Python ------------------------------------------------------------------------------


@numba.njit(cache=True)
def journal(st):
    """The quiet frames ended since the last call, emptied: per frame (frame slot, candidates, seq) and
    (t_start, t_end); per candidate, frames in order: device, outcome and (distance, received power,
    SINR)."""
    j, c = st.ints[I_JOURNAL_FRAMES], st.ints[I_JOURNAL_CANDIDATES]
    st.ints[I_JOURNAL_FRAMES], st.ints[I_JOURNAL_CANDIDATES] = 0, 0
    return (
        st.j_frames[:j].copy(), st.j_times[:j].copy(), st.j_cand[:c].copy(), st.j_outcome[:c].copy(),
        st.j_links[:, :c].copy(),
    )  # fmt: skip


@numba.njit(cache=True)
def enqueue(st, d, f, fs, payload_bits, duration_s, quiet, now, eid):
    """EdcaMac.enqueue of a frame (frame slot fs) of device d on function f (`quiet`: its end goes to the
    journal, not to Python): dropped at a full queue;
    sent at once if the function has no backoff pending and the device sensed the medium idle for AIFS;
    else queued, with a new countdown if none was pending. Returns (QUEUED / SENT / DROPPED, the next eid,
    the next event's (t, priority, eid))."""
    code, eid = _enqueue(st, d, f, fs, payload_bits, duration_s, quiet, now, eid)
    return code, eid, head(st)


@numba.njit(cache=True)
def _enqueue(st, d, f, fs, payload_bits, duration_s, quiet, now, eid):
    """`enqueue` without the next event: (QUEUED / SENT / DROPPED, the next eid)."""
    if st.queued[d] >= st.ints[I_QUEUE_LIMIT]:
        return DROPPED, eid
    st.frame_f[fs, 0], st.frame_f[fs, 1], st.quiet[fs] = payload_bits, duration_s, quiet
    st.queue[d, f, (st.q_head[d, f] + st.q_len[d, f]) % st.queue.shape[2]] = fs
    st.q_len[d, f] += 1
    st.queued[d] += 1
    code = QUEUED
    if st.counter[d, f] < 0:  # no countdown under way (the queue was empty, no post-backoff)
        idle_s = _sensed_idle_since_s(st, d, now, VULNERABLE_US / 1e6)
        idle_for_us = -1 if idle_s != idle_s else _us(now) - _us(_aifs_from_s(st, d, idle_s))
        if idle_for_us >= st.aifs_us[f]:
            eid = _send(st, d, f, now, eid)
            code = SENT
        else:
            _draw(st, d, f)
            eid = _count_sensed(st, d, f, _us(now) - st.aifs_us[f], now, eid)
    return code, eid


@numba.njit(cache=True)
def plan(st, p_bsm, p_f, p_first, p_t, msg_next, now, eid, serve_first):
    """Take a plan of quiet BSMs (per BSM: device, function, frame slot; payload bits, duration s; per
    instant: its first BSM (one more: the end) and time, from now on) and schedule its first instant as
    Kernel.at(time, SEND) at `now` would, with the next eid; with `serve_first` (it is due now) the next
    `advance` serves it at once instead (the caller's, bounded by now). `msg_next`: the run's (1,) message
    id counter. The World as bound now is the plan's (I_WORLD_STAMP, kept by Python). Returns (the next
    eid, the next event's (t, priority, eid))."""
    st.p_bsm, st.p_f, st.p_first, st.p_t, st.msg_next = p_bsm, p_f, p_first, p_t, msg_next
    st.ints[I_PLAN_INSTANTS], st.ints[I_PLAN_STAMP] = len(p_t), st.ints[I_WORLD_STAMP]
    st.ints[I_SERVE_NOW] = serve_first
    if not serve_first:
        _push(st, now, p_t[0], SEND, eid, PLANNED, 0, 0, 0)
        eid += 1
    return eid, head(st)


@numba.njit(cache=True)
def _serve(st, j, now, eid):
    """Instant j of the plan: each of its BSMs takes the next message id and is enqueued (quiet), as the
    BSM schedule's handler does in row order; those dropped at a full queue listed in `drops`. Then the
    next instant is scheduled (its eid taken after this instant's, as the schedule's next wait is)."""
    a, b = st.p_first[j], st.p_first[j + 1]
    if len(st.drops) < b - a:
        st.drops = np.zeros(b - a, np.int64)
    n_drops = 0
    for i in range(a, b):
        d, f, fs = st.p_bsm[i, 0], st.p_bsm[i, 1], st.p_bsm[i, 2]
        st.frame_msg[fs], st.frame_t[fs] = st.msg_next[0], now
        st.msg_next[0] += 1
        code, eid = _enqueue(st, d, f, fs, st.p_f[i, 0], st.p_f[i, 1], True, now, eid)
        if code == DROPPED:
            st.drops[n_drops] = i
            n_drops += 1
    st.ints[I_DROPS] = n_drops
    if j + 1 < st.ints[I_PLAN_INSTANTS]:
        _push(st, now, st.p_t[j + 1], SEND, eid, PLANNED, j + 1, 0, 0)
        eid += 1
    return eid


@numba.njit(cache=True)
def planned(st, fs):
    """The message ids and enqueue times a plan's instants gave the frame slots fs."""
    return st.frame_msg[fs], st.frame_t[fs]


@numba.njit(cache=True)
def drops(st):
    """The plan's BSMs dropped at a full queue at the last instant served (then forgotten)."""
    out = st.drops[: st.ints[I_DROPS]].copy()
    st.ints[I_DROPS] = 0
    return out


@numba.njit(cache=True)
def advance(st, until_t, until_priority, until_eid, eid):
    """Process the engine's events before (until_t, until_priority, until_eid) in order, returning after a
    frame's end that is not quiet (a quiet one goes to the journal) or a plan's instant Python must see.
    Returns (its air slot, or DONE / NEED_SLOTS (the air has too few free slots: add some and call again)
    / PLAN_RETURN / PLAN_STOP, its frame slot (the plan's instant), its time, the next eid, the next
    event's (t, priority, eid))."""
    if st.ints[I_SERVE_NOW]:  # a plan's first instant, due at until_t (`plan`)
        if st.air_meta[1] < st.p_first[1] - st.p_first[0]:
            return NEED_SLOTS, -1, until_t, eid, head(st)
        st.ints[I_SERVE_NOW] = 0
        eid = _serve(st, 0, until_t, eid)
        if st.ints[I_DROPS] or st.ints[I_PLAN_INSTANTS] == 1:
            return PLAN_RETURN, 0, until_t, eid, head(st)
    while st.ints[I_HEAP_N]:
        t, p, e = st.ht[0], st.hi[0, H_PRIORITY], st.hi[0, H_EID]
        if t > until_t or (t == until_t and (p > until_priority or (p == until_priority and e >= until_eid))):
            break
        kind = st.hi[0, H_KIND]
        if kind == ACCESS and st.air_meta[1] == 0:
            return NEED_SLOTS, -1, t, eid, head(st)
        if kind == PLANNED:  # each BSM of the instant may go on the air at once
            j = st.hi[0, H_A]
            if st.air_meta[1] < st.p_first[j + 1] - st.p_first[j]:
                return NEED_SLOTS, -1, t, eid, head(st)
        last = _pop(st)
        a, b, gen = st.hi[last, H_A], st.hi[last, H_B], st.hi[last, H_GEN]
        if kind == ACCESS:
            eid = _expire(st, a, b, gen, t, eid)
            continue
        if kind == PLANNED:
            if st.ints[I_WORLD_STAMP] != st.ints[I_PLAN_STAMP]:
                return PLAN_STOP, a, t, eid, head(st)
            eid = _serve(st, a, t, eid)
            if st.ints[I_DROPS] or a + 1 == st.ints[I_PLAN_INSTANTS]:
                return PLAN_RETURN, a, t, eid, head(st)
            continue
        eid = _end(st, a, b, t, eid)
        if st.quiet[b]:
            _journal(st, a, b)
            continue
        return a, b, t, eid, head(st)
    return DONE, -1, 0.0, eid, head(st)
