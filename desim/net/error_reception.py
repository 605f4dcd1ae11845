"""Reception by error rate (a reception model of radio_models.error_rate, e.g. "nist"), as ns-3 and Veins
decide it: on each frame's instantaneous power, with receiver state.

At a frame's start, a candidate detects its preamble if the frame's power (path loss, shadowing and this
frame's fading) reaches the model's detect_dbm and its SNR against noise plus the frames already on the
air reaches detect_snr_db; a receiver not transmitting and not locked on an earlier frame still on the
air locks on it. A receiver already locked gives its lock up only
- to a stronger frame starting within PREAMBLE_DETECTION_S of the locked one: frames whose preambles
  arrive together compete and the strongest is kept, and if it is then not detected (SNR against the
  others) neither is (ns-3.37 PhyEntity::EndPreambleDetectionPeriod, PreambleDetectionDuration 4 us);
- with frame capture (the model's capture_margin_db), to a frame stronger by the margin that starts
  within the locked frame's preamble (ns-3.37 SimpleFrameCaptureModel; off by default, as in ns-3).
At its end, each locked receiver decodes it chunk by chunk: the SINR is constant between the start and
end instants of the overlapping frames; the SIGNAL field (the 8 us after the 32 us preamble) goes at
the base mode, the rest at the data rate, each chunk with the bits of its share of its field (the
preamble carries none: its detection is the threshold above, as in ns-3.37
InterferenceHelper::CalculateNonHtPhyHeaderPer); success = product of the chunks' success rates,
decided by a draw from the channel's stream. Frames below the model's floor_dbm at a receiver are not
seen there (no power anywhere).

Causes (the first that applies, desim.net.frames): out_of_range; below_sensitivity (the frame's power
misses detect_dbm, or its SNR detect_snr_db against noise alone); half_duplex; channel_interval;
receiver_busy (the receiver was locked on another frame when this one began); collision (not detected
because of other frames, its lock taken by a stronger frame, or lost in decoding where noise alone would
have let it through); fading (lost at the SNR of its faded power); else delivered.
"""

import numba
import numpy as np

from desim.net import frames
from desim.net.frames import COLLISION, DELIVERED, FADING, RECEIVER_BUSY
from desim.numba_cache import depends_on
from radio_models import compiled
from radio_models.error_rate import SIGNAL_BITS
from radio_models.phy80211p import PREAMBLE_US, RATES_MBPS, SERVICE_BITS, SIGNAL_US, TAIL_BITS

SIGNAL_START_S, HEADER_S = PREAMBLE_US / 1e6, (PREAMBLE_US + SIGNAL_US) / 1e6
"""The SIGNAL field starts after the preamble; the data after both [IEEE 802.11-2016 17.3.2, 10 MHz]."""
PREAMBLE_DETECTION_S = 4e-6
"""Frames starting within this of each other compete for the lock (ns-3.37 PreambleDetectionDuration)."""
CAPTURE_WINDOW_S = PREAMBLE_US / 1e6
"""Frame capture switches to a frame that starts within the locked frame's preamble (10 MHz: 32 us)."""

depends_on(__file__, compiled.__file__, frames.__file__)


@numba.njit(cache=True)
def lock_pass(rx_dbm, candidates, noise_dbm, noise_mw, detect_dbm, detect_snr_db, on_air_mw, on_air_senders,
          released, competed, locked_until_s, lock_tx, t_start_s, t_end_s, tx_id):  # fmt: skip
    """Per candidate: whether it detects the frame without others (power and SNR against noise, the
    ErrorRateModel thresholds), whether it locks on it and whether it is busy (locked on another frame it
    keeps); the channel's locks updated. With frames on the air (their power `on_air_mw` at each candidate,
    summed in their order, and their senders), a candidate may lock if it detects the frame against noise
    and them, does not send, and holds no lock or had it `released`; one that holds a lock it keeps is busy
    unless its frame `competed` for it (a collision). Alone on the air (no rows in on_air_mw; released and
    competed unused), every candidate that detects it locks and none is busy. Returns the three as the rows
    of one (3, n) array."""
    n = len(candidates)
    flags = np.zeros((3, n), np.bool_)
    detectable, locked, busy = flags[0], flags[1], flags[2]
    for i in range(n):
        detectable[i] = rx_dbm[i] >= detect_dbm and rx_dbm[i] - noise_dbm >= detect_snr_db
    if on_air_mw.shape[0] == 0:
        locked[:] = detectable
    else:
        for i in range(n):
            d = candidates[i]
            held = locked_until_s[d] > t_start_s
            if not (rx_dbm[i] >= detect_dbm or held):
                continue
            others = 0.0
            for f in range(on_air_mw.shape[0]):
                others += on_air_mw[f, i]
            snr_db = rx_dbm[i] - 10.0 * np.log10(noise_mw + others)
            sending = False
            for f in range(len(on_air_senders)):
                sending |= on_air_senders[f] == d
            detected = rx_dbm[i] >= detect_dbm and snr_db >= detect_snr_db
            locked[i] = detected and not sending and (not held or released[i])
            busy[i] = held and not released[i] and not competed[i]
            if released[i] and not locked[i]:
                locked_until_s[d], lock_tx[d] = t_start_s, -1
    for i in range(n):
        if locked[i]:
            locked_until_s[candidates[i]], lock_tx[candidates[i]] = t_end_s, tx_id
    return flags


def decode_at_end(channel, tx, overlapping: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(outcome code, lowest chunk SINR dB, below sensitivity) per candidate of an ended frame decoded by a
    model without compiled tables (`overlapping`: the air's slots of the frames overlapping it; a table
    model decodes in desim.net.air_core.end_frame); the medium applies the receivers' state (channel
    interval, half duplex) and then below sensitivity over it. Only the locked candidates are decoded
    (one draw each)."""
    model, rate = channel.reception, channel.cfg.rate_mbps
    data_bits = 8 * tx.frame.mpdu_bytes + SERVICE_BITS + TAIL_BITS  # [IEEE 802.11-2016 17.3.5]
    detectable, locked, busy = tx.flags()
    locked = locked.nonzero()[0]
    snr_db = tx.rx_dbm - channel.noise_dbm
    if overlapping:
        success, alone, worst_db = _chunked(channel, tx, overlapping, locked, data_bits, snr_db[locked])
    else:
        alone = model.frame_success(snr_db[locked], data_bits, rate)
        success, worst_db = alone, snr_db
    outcome = _outcomes(busy, locked, channel.rng.random(len(locked)), success, alone)
    return outcome, worst_db, ~detectable  # not detectable even without others


def _chunked(
    channel, tx, overlapping: list, locked: np.ndarray, data_bits: int, alone_db: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Success probability of the locked candidates over the chunks of constant SINR, the same at their
    SNR `alone_db` without interference (ErrorRateModel.frame_success), and every candidate's lowest chunk
    SINR (dB). The chunks of each field are the rows of one matrix (`_field_chunks`), with the field at
    alone_db as its last row, so that the model is called once per field; the chunks' success is
    multiplied in time order (`_product`)."""
    model = channel.reception
    signal_db, signal_bits, data_db, data_bits_c, worst_db = _field_chunks(
        *_chunk_inputs(channel, tx, overlapping), float(SIGNAL_BITS), float(data_bits), locked, alone_db
    )
    signal = model.chunk_success(signal_db, signal_bits[:, None], RATES_MBPS[0])
    data = model.chunk_success(data_db, data_bits_c[:, None], channel.cfg.rate_mbps)
    return _product(signal[:-1], data[:-1]), signal[-1] * data[-1], worst_db


def _chunk_inputs(channel, tx, overlapping: list[int]) -> tuple:
    """What the chunked pass takes of a frame and the frames overlapping it (the air's slots): its start and
    end, its SIGNAL field's and data's starts, their starts and ends, their power at its candidates, its
    power (mW), the noise (mW)."""
    air = channel.air
    times = air.times[overlapping]
    return (
        tx.t_start_s, tx.t_end_s, tx.t_start_s + SIGNAL_START_S, tx.t_start_s + HEADER_S,
        times[:, 0].copy(), times[:, 1].copy(), air.power_mw[overlapping][:, tx.candidates],
        np.power(10.0, tx.rx_dbm / 10.0), channel.noise_mw,
    )  # fmt: skip


@numba.njit(cache=True)
def _chunk_edges(t_start_s, t_end_s, signal_s, data_s, starts, ends):
    """The instants the SINR may change at within a frame, ascending: its start, end, SIGNAL field's and
    data's starts, and every start or end of an overlapping frame inside it."""
    edges = [t_start_s, t_end_s, signal_s, data_s]
    for f in range(len(starts)):
        for t in (starts[f], ends[f]):
            if t > t_start_s and t < t_end_s:
                edges.append(t)
    return np.unique(np.array(edges))


@numba.njit(cache=True)
def _interference(lo, hi, starts, ends, powers, out):
    """out[i]: the summed power at candidate i of the frames on the air over [lo, hi), in their order."""
    out[:] = 0.0
    for f in range(len(starts)):
        if starts[f] < hi and ends[f] > lo:
            for i in range(len(out)):
                out[i] += powers[f, i]


@numba.njit(cache=True)
def decode_chunked(t_start_s, t_end_s, signal_s, data_s, starts, ends, powers, rx_mw, noise_mw, rx_dbm,
                    noise_dbm, locked, busy, header_bits, payload_bits, xp0, fp0, xp1, fp1, floor,
                    stream):  # fmt: skip
    """`decode_at_end` of an overlapped frame with a table model, in one pass over its chunks (those of
    `_field_chunks`): each locked candidate's success multiplied chunk by chunk in time order
    (radio_models.compiled.table_success's factors at the chunk's SINR and bits), its success alone, one
    uniform draw each from the channel's stream in order (`_outcomes`), every candidate's lowest SINR."""
    edges = _chunk_edges(t_start_s, t_end_s, signal_s, data_s, starts, ends)
    n = len(rx_mw)
    success = np.ones(n)
    most_mw = np.zeros(n)
    interference = np.empty(n)
    data_bits_per_s = payload_bits / max(t_end_s - data_s, 1e-12)
    for c in range(len(edges) - 1):
        lo, hi = edges[c], edges[c + 1]
        _interference(lo, hi, starts, ends, powers, interference)
        for i in range(n):
            most_mw[i] = max(most_mw[i], interference[i])
        if lo < signal_s:
            continue
        data = lo >= data_s
        bits = data_bits_per_s * (hi - lo) if data else header_bits * (hi - lo) / (data_s - signal_s)
        xp, fp = (xp1, fp1) if data else (xp0, fp0)
        for i in range(n):
            if locked[i]:
                sinr_db = 10.0 * np.log10(rx_mw[i] / (noise_mw + interference[i]))
                success[i] *= np.exp(bits * compiled.interp(sinr_db, xp, fp, floor, 0.0))
    outcome = np.full(n, COLLISION, np.int8)
    worst_db = np.empty(n)  # 10 log10(rx / (noise + I)) falls as I grows: its lowest is at the largest I
    for i in range(n):
        worst_db[i] = 10.0 * np.log10(rx_mw[i] / (noise_mw + most_mw[i]))
        if locked[i]:
            alone = compiled.table_success(
                rx_dbm[i] - noise_dbm, header_bits, payload_bits, xp0, fp0, xp1, fp1, floor
            )
            d = compiled.uniform(stream)
            outcome[i] = DELIVERED if d < success[i] else (COLLISION if d < alone else FADING)
        elif busy[i]:
            outcome[i] = RECEIVER_BUSY
    return outcome, worst_db


@numba.njit(cache=True)
def _field_chunks(t_start_s, t_end_s, signal_s, data_s, starts, ends, powers, rx_mw, noise_mw, signal_bits,
                  data_bits, locked, alone_db):  # fmt: skip
    """The frame's chunks of constant SINR: between its start, its SIGNAL field's start, its data's start,
    its end and every start or end of an overlapping frame (`starts`, `ends`; power `powers` at each
    candidate) inside it. Returns the SINR (dB) of the locked candidates in the SIGNAL field's chunks and
    in the data's (rows in time order, then one row of `alone_db` with the whole field's bits) and the bits
    of each row (a chunk's share of its field's), and every candidate's lowest SINR over all chunks (the
    preamble's too). Interference is summed frame by frame in their order."""
    edges = _chunk_edges(t_start_s, t_end_s, signal_s, data_s, starts, ends)
    n_chunks, n, n_locked = len(edges) - 1, len(rx_mw), len(locked)
    n_signal = 0
    for c in range(n_chunks):
        if edges[c] >= signal_s and edges[c] < data_s:
            n_signal += 1
    n_data = 0
    for c in range(n_chunks):
        if edges[c] >= data_s:
            n_data += 1
    signal_db = np.empty((n_signal + 1, n_locked))
    data_db = np.empty((n_data + 1, n_locked))
    signal_c = np.empty(n_signal + 1)
    data_c = np.empty(n_data + 1)
    signal_db[n_signal], signal_c[n_signal] = alone_db, signal_bits
    data_db[n_data], data_c[n_data] = alone_db, data_bits
    most_mw = np.zeros(n)  # the largest interference over the chunks: the lowest SINR's
    interference = np.empty(n)
    data_bits_per_s = data_bits / max(t_end_s - data_s, 1e-12)
    k_signal = 0
    k_data = 0
    for c in range(n_chunks):
        lo, hi = edges[c], edges[c + 1]
        _interference(lo, hi, starts, ends, powers, interference)
        for i in range(n):
            most_mw[i] = max(most_mw[i], interference[i])
        if lo >= data_s:
            for j in range(n_locked):
                i = locked[j]
                data_db[k_data, j] = 10.0 * np.log10(rx_mw[i] / (noise_mw + interference[i]))
            data_c[k_data] = data_bits_per_s * (hi - lo)
            k_data += 1
        elif lo >= signal_s:
            for j in range(n_locked):
                i = locked[j]
                signal_db[k_signal, j] = 10.0 * np.log10(rx_mw[i] / (noise_mw + interference[i]))
            signal_c[k_signal] = signal_bits * (hi - lo) / (data_s - signal_s)
            k_signal += 1
    worst_db = np.empty(n)  # 10 log10(rx / (noise + I)) falls as I grows: its lowest is at the largest I
    for i in range(n):
        worst_db[i] = 10.0 * np.log10(rx_mw[i] / (noise_mw + most_mw[i]))
    return signal_db, signal_c, data_db, data_c, worst_db


@numba.njit(cache=True)
def _product(signal, data):
    """The product over the rows of `signal` then of `data` (the chunks in time order), per column."""
    n = signal.shape[1]
    success = np.ones(n)
    for rows in (signal, data):
        for r in range(rows.shape[0]):
            for j in range(n):
                success[j] *= rows[r, j]
    return success


@numba.njit(cache=True)
def decode_alone(
    rx_dbm, noise_dbm, locked, busy, header_bits, payload_bits, xp0, fp0, xp1, fp1, floor, stream
):
    """`decode_at_end` of a frame alone on the air with a table model (radio_models.compiled.table_success):
    outcome codes and SNR (dB) per candidate, one uniform draw from the channel's stream per locked one in
    order (as `_outcomes` takes them)."""
    n = len(rx_dbm)
    snr_db = np.empty(n)
    outcome = np.full(n, COLLISION, np.int8)
    for i in range(n):
        snr_db[i] = rx_dbm[i] - noise_dbm
        if locked[i]:
            p = compiled.table_success(snr_db[i], header_bits, payload_bits, xp0, fp0, xp1, fp1, floor)
            outcome[i] = DELIVERED if compiled.uniform(stream) < p else FADING
        elif busy[i]:
            outcome[i] = RECEIVER_BUSY
    return outcome, snr_db


@numba.njit(cache=True)
def _outcomes(busy, locked, draw, success, alone):
    """Outcome code per candidate: the locked ones (indices `locked`) delivered if their draw is below the
    success probability, else a collision if noise alone would have let it through (`alone`), else
    fading; the unlocked ones receiver_busy where `busy`, else a collision."""
    outcome = np.full(len(busy), COLLISION, np.int8)
    for i in range(len(busy)):
        if busy[i]:
            outcome[i] = RECEIVER_BUSY
    for j in range(len(locked)):
        d = draw[j]
        outcome[locked[j]] = DELIVERED if d < success[j] else (COLLISION if d < alone[j] else FADING)
    return outcome
