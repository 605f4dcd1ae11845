"""A run of consecutive DsrcFrames of a tap block as arrays: their rows, counts and hops built at once.

A DsrcFrame stands for a Transmitted, a Receptions and two Hops (desim.net.batches); the rows built here
are those tap_rows would build from them, in the same order (a frame's transmission row, then its
reception rows if the record level keeps them; its access and airtime hops, then its receivers'
propagation and host hops if kept). The run reads each frame's scalars in one pass and concatenates its
per-candidate arrays once. Its counts and online aggregates are one compiled pass over every candidate
(`DsrcRun.tally`), which also lists the kept frames' candidates; the rows are then array operations over
those only (a frame's rows placed by masks and offsets), not numpy calls per frame.
"""

from typing import NamedTuple

import numba
import numpy as np

from desim.net import frames, reception_stats
from desim.net.batches import DsrcFrame, DsrcFrames
from desim.net.frames import DELIVERED, OUTCOMES, Frame
from desim.net.reception_stats import (
    DISTANCE_BIN_M,
    DISTANCE_BINS,
    END_TO_END,
    LATENCY_EDGES_S,
    distance_row,
    latency_bin,
)
from desim.net.tap_rows import Vocabulary, nullable
from desim.numba_cache import depends_on
from desim.recorder import Coded

depends_on(__file__, reception_stats.__file__, frames.__file__)

_FLOAT_COLUMNS = ("t_arrival_s", "distance_m", "rx_power_dbm", "sinr_db", "latency_s")
HOPS = ("access", "airtime", "propagation", "host", END_TO_END)
"""The latency histograms' hops of a DSRC frame, in `Tally.hops` order."""
ACCESS, AIRTIME, PROPAGATION, HOST, E2E = range(len(HOPS))


def _joined(parts: list[np.ndarray], dtype) -> np.ndarray:
    return np.concatenate(parts) if parts else np.zeros(0, dtype)


class Tally(NamedTuple):
    """A run's counts per group of frames (G groups, D delivered receptions, K kept candidates)."""

    reception_counts: np.ndarray
    """(G, (DISTANCE_BINS + 1) x len(OUTCOMES)) candidates per distance bin and outcome
    (desim.net.reception_stats.ReceptionCounts)."""
    hops: np.ndarray
    """(G, len(HOPS), len(LATENCY_EDGES_S)) latencies per bin."""
    hops_n: np.ndarray
    """(G, len(HOPS)) finite latencies counted."""
    receptions: np.ndarray
    """(G, 4): candidates, delivered, delivered within the PDR range, candidates within it."""
    outcomes: np.ndarray
    """(len(OUTCOMES),) candidates per outcome."""
    latency_s: np.ndarray
    """(D,) generation to host of each delivered reception, in order."""
    latency_group: np.ndarray
    """(D,) its group."""
    n_delivered: np.ndarray
    """(F,) delivered receptions per frame."""
    kept: tuple[np.ndarray, np.ndarray, np.ndarray]
    """The kept frames' candidates (K, in order): their positions among all candidates, their frames and
    their indices into host_s (-1: not delivered); the rows read them."""


class DsrcRun:
    """Consecutive ended DSRC frames and, per frame, whether the record level keeps its per-receiver rows
    (`of_records`: from DsrcFrame and DsrcFrames records).

    Per frame (F): messages, streams, n_candidates, the times; per candidate (C, frames in order):
    outcome, the frame's end there, distance, device, power and SINR; per accepted reception: host
    latency. `tally` counts them and lists the kept frames' candidates, which the rows read."""

    def __init__(self, frames: list[Frame], relays: list[str], channel, times, per_candidate, keep, ids):
        """`times`: (t_start_s, t_end_s) per frame; `per_candidate`: (n_candidates, outcome, end_s,
        distance_m, candidates, rx_power_dbm, sinr_db, host_s) of every candidate (host_s: of every
        accepted reception)."""
        self.keep, self.ids, self.relays = keep, ids, relays
        """ids: device ids by device index (DeviceTable.ids, one append-only list)."""
        m = [f.message for f in frames]
        self.messages = m
        self.streams = [
            (x.cls, x.simulated, "dsrc", c, r) for x, c, r in zip(m, channel, relays, strict=True)
        ]
        """Each frame's key in the online aggregates: (cls, simulated, path, channel, relay)."""
        self.frame_bytes = [f.mpdu_bytes for f in frames]
        self.t_start_s, self.t_end_s = times
        self.t_gen_s = np.fromiter((x.t_gen_s for x in m), float, len(m))
        t_enqueue_s = np.fromiter((f.t_enqueue_s for f in frames), float, len(frames))
        n_cand, outcome, end_s, distance_m, candidates, rx_power_dbm, sinr_db, host_s = per_candidate
        self.n_candidates = np.ascontiguousarray(n_cand, np.int64)  # a journal's is a column: one signature
        self.access_s, self.airtime_s = self.t_start_s - t_enqueue_s, self.t_end_s - self.t_start_s
        self.outcome, self.distance_m = outcome, distance_m
        self.end_s = end_s
        """The frame's end at each candidate (propagation included)."""
        self.candidates, self.rx_power_dbm, self.sinr_db = candidates, rx_power_dbm, sinr_db
        self.host_s = host_s
        """Per accepted reception (candidates delivered, in order)."""

    def tally(self, group: np.ndarray, n_groups: int, pdr_range_m: float) -> Tally:
        """The run's counts with each frame in group `group` (F,) of n_groups (one compiled pass), and the
        kept frames' candidates the rows are built from."""
        kept_n = int(self.n_candidates[self.keep].sum())
        out = _tally(
            group, n_groups, self.n_candidates, self.keep, self.t_gen_s, self.t_end_s, self.access_s,
            self.airtime_s, self.outcome, self.end_s, self.distance_m, self.host_s, pdr_range_m,
            len(OUTCOMES), DISTANCE_BIN_M, DISTANCE_BINS, LATENCY_EDGES_S, kept_n,
        )  # fmt: skip
        *counts, kept_at, kept_frame, kept_host = out
        return Tally(*counts, (kept_at, kept_frame, kept_host))

    @classmethod
    def of_records(cls, records: list[DsrcFrame | DsrcFrames], keep: np.ndarray) -> "DsrcRun":
        """The frames of consecutive records (a DsrcFrame is one, a DsrcFrames many; `keep` per frame):
        each record's scalars read in one pass, the per-candidate arrays concatenated once (the rows
        gather the kept candidates' receivers, powers and SINRs from them); one DsrcFrames: its arrays as
        they are."""
        if len(records) == 1 and type(records[0]) is DsrcFrames:
            r = records[0]
            per_candidate = (
                r.n_candidates, r.outcome, r.end_s, r.distance_m, r.candidates, r.rx_power_dbm, r.sinr_db,
                r.host_s,
            )  # fmt: skip
            times = (r.t_start_s, r.t_end_s)
            return cls(r.frames, [""] * len(r.frames), r.channel.tolist(), times, per_candidate, keep, r.ids)
        frames, relays, channel, t_start_s, t_end_s, n_cand, host = [], [], [], [], [], [], []
        columns = ([], [], [], [], [], [])
        """Per candidate: outcome, end at the candidate, distance, device, power, SINR."""

        def add(*arrays) -> None:
            for column, values in zip(columns, arrays, strict=True):
                column.append(values)

        for r in records:
            if type(r) is DsrcFrames:
                k = len(r.frames)
                frames.extend(r.frames)
                relays.extend([""] * k)
                channel.extend(r.channel.tolist())
                t_start_s.extend(r.t_start_s.tolist())
                t_end_s.extend(r.t_end_s.tolist())
                n_cand.extend(r.n_candidates.tolist())
                add(r.outcome, r.end_s, r.distance_m, r.candidates, r.rx_power_dbm, r.sinr_db)
                host.append(r.host_s)
                continue
            a = r.aired
            frames.append(a.frame)
            relays.append(r.relay)
            channel.append(a.channel)
            t_start_s.append(a.t_start_s)
            t_end_s.append(a.t_end_s)
            n_cand.append(len(a.candidates))
            if len(a.candidates):
                add(r.outcome, a.arrival_s, a.distance_m, a.candidates, a.rx_power_dbm, a.sinr_db)
                if len(r.delivered):
                    host.append(r.host_s)
        outcome, end_s, distance, cand, power, sinr = (
            _joined(c, t)
            for c, t in zip(columns, (np.int8, float, float, np.int64, float, float), strict=True)
        )
        per_candidate = (n_cand, outcome, end_s, distance, cand, power, sinr, _joined(host, float))
        times = (np.array(t_start_s, float), np.array(t_end_s, float))
        return cls(frames, relays, channel, times, per_candidate, keep, records[-1].ids)

    def _kept_rows(self, kept) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The kept frames' candidates (Tally.kept): their positions among all candidates, their frames,
        whether delivered and their arrival at the host where delivered (else the frame's end there)."""
        at, frame, host = kept
        delivered = host >= 0
        arrival_s = self.end_s[at]
        arrival_s[delivered] += self.host_s[host[delivered]]
        return at, frame, delivered, arrival_s

    def message_rows(self, vocab: Vocabulary, tally: Tally) -> dict[str, object]:
        """`messages` columns (tap_rows.message_rows of the frames' Transmitted and kept Receptions), from
        the run's tally."""
        n_rx = np.where(self.keep, self.n_candidates, 0)
        per_frame = n_rx + 1
        total = int(per_frame.sum())
        tx_row = np.zeros(total, bool)
        tx_row[np.cumsum(per_frame) - per_frame] = True
        at, frame, delivered, arrival_s = self._kept_rows(tally.kept)
        t_gen_s = self.t_gen_s[frame]
        floats = {
            "t_arrival_s": np.where(delivered, arrival_s, np.nan),
            "distance_m": self.distance_m[at],
            "rx_power_dbm": self.rx_power_dbm[at],
            "sinr_db": self.sinr_db[at],
            "latency_s": np.where(delivered, arrival_s - t_gen_s, np.nan),
        }
        receivers = vocab.receivers(Coded(self.candidates[at], self.ids))
        outcomes = vocab.outcome_codes[self.outcome[at]]
        m = self.messages

        def per_row(tx_value, rx_values: np.ndarray, dtype) -> np.ndarray:
            column = np.full(total, tx_value, dtype)
            column[~tx_row] = rx_values
            return column

        def repeat(values, dtype) -> np.ndarray:
            return np.repeat(np.array(values, dtype), per_frame)

        def strings(values) -> Coded:
            return vocab.column(np.repeat(vocab.codes(values), per_frame))

        return {
            "msg_id": repeat([x.msg_id for x in m], np.int64),
            "cls": strings([x.cls for x in m]),
            "path": vocab.column(np.full(total, vocab.code("dsrc"), np.int64)),
            "channel": repeat([s[3] for s in self.streams], np.int16),
            "event": vocab.column(np.where(tx_row, vocab.code("tx"), vocab.code("rx"))),
            "sender": strings([x.sender_id for x in m]),
            "receiver": vocab.column(per_row(vocab.code(""), receivers, np.int64)),
            "resolution": strings([x.resolution for x in m]),
            "t_gen_s": np.repeat(self.t_gen_s, per_frame),
            "t_start_s": np.repeat(self.t_start_s, per_frame),
            "payload_bytes": repeat([len(x.payload) for x in m], np.int32),
            "frame_bytes": repeat(self.frame_bytes, np.int32),
            "outcome": vocab.column(per_row(vocab.code("sent"), outcomes, np.int64)),
            "relay": strings(self.relays),
            "simulated": repeat([s[1] for s in self.streams], bool),
        } | {name: nullable(per_row(np.nan, floats[name], float), tx_row) for name in _FLOAT_COLUMNS}

    def latency_rows(self, vocab: Vocabulary, tally: Tally) -> dict[str, object]:
        """`latency` columns (tap_rows.latency_rows of the frames' shared hops and kept receiver hops), from
        the run's tally: per frame its access and airtime rows, then, if kept, its propagation rows and its
        host rows."""
        n_kept = np.where(self.keep, tally.n_delivered, 0)
        per_frame = 2 + 2 * n_kept
        total = int(per_frame.sum())
        first = np.cumsum(per_frame) - per_frame
        access, airtime = vocab.code("access"), vocab.code("airtime")
        propagation, host = vocab.code("propagation"), vocab.code("host")
        hop = np.empty(total, np.int64)
        hop[first], hop[first + 1] = access, airtime
        receiver = np.full(total, vocab.code(""), np.int64)
        latency_s = np.empty(total)
        latency_s[first], latency_s[first + 1] = self.access_s, self.airtime_s
        at, frame, host_at = tally.kept
        delivered = host_at >= 0
        if delivered.any():
            at, frame, host_at = at[delivered], frame[delivered], host_at[delivered]
            k = n_kept[frame]
            rank = np.arange(len(frame)) - (np.cumsum(n_kept) - n_kept)[frame]
            at_propagation = first[frame] + 2 + rank
            at_host = at_propagation + k
            hop[at_propagation], hop[at_host] = propagation, host
            codes = vocab.receivers(Coded(self.candidates[at], self.ids))
            receiver[at_propagation], receiver[at_host] = codes, codes
            latency_s[at_propagation] = self.end_s[at] - self.t_end_s[frame]
            latency_s[at_host] = self.host_s[host_at]
        return {
            "msg_id": np.repeat(np.array([x.msg_id for x in self.messages], np.int64), per_frame),
            "path": vocab.column(np.full(total, vocab.code("dsrc"), np.int64)),
            "receiver": vocab.column(receiver),
            "hop": vocab.column(hop),
            "latency_s": latency_s,
        }


@numba.njit(cache=True)
def _count_hops(hops, groups, hop, values, edges_s):
    """Count each latency in `values` in its bin of the flat (group, hop, bin) `hops`: row groups[i]."""
    n_hops, n_edges = len(HOPS), len(edges_s)
    for i in range(len(values)):
        b = latency_bin(values[i], edges_s)
        if b >= 0:
            hops[(groups[i] * n_hops + hop) * n_edges + b] += 1


@numba.njit(cache=True)
def _tally(
    group, n_groups, n_candidates, keep, t_gen_s, t_end_s, access_s, airtime_s, outcome, end_s, distance_m,
    host_s, pdr_range_m, n_outcomes, bin_m, n_bins, edges_s, kept_n,
):  # fmt: skip
    """DsrcRun.tally's pass: the Tally's arrays, then the delivered receptions per frame and the kept
    frames' candidates (position, frame, index into host_s or -1). A reception's end-to-end latency is
    (end + host) - t_gen, its propagation end - t_end: the float64 operations of the array code. The
    latencies are binned after the pass over the candidates, each hop in a loop of its own (a bin costs
    half as much there as among the candidates' branches)."""
    reception_counts = np.zeros((n_groups, (n_bins + 1) * n_outcomes), np.int64)
    receptions = np.zeros((n_groups, 4), np.int64)
    outcomes = np.zeros(n_outcomes, np.int64)
    latency_s = np.empty(len(host_s))
    propagation_s = np.empty(len(host_s))
    latency_group = np.empty(len(host_s), np.int64)
    n_delivered = np.zeros(len(group), np.int64)
    kept_at = np.empty(kept_n, np.int64)
    kept_frame = np.empty(kept_n, np.int64)
    kept_host = np.empty(kept_n, np.int64)
    c = d = k = 0
    for f in range(len(group)):
        g = group[f]
        for _ in range(n_candidates[f]):
            o, distance = outcome[c], distance_m[c]
            outcomes[o] += 1
            reception_counts[g, distance_row(distance, bin_m, n_bins) * n_outcomes + o] += 1
            in_range = distance <= pdr_range_m
            receptions[g, 0] += 1
            receptions[g, 3] += in_range
            host_at = -1
            if o == DELIVERED:
                receptions[g, 1] += 1
                receptions[g, 2] += in_range
                propagation_s[d] = end_s[c] - t_end_s[f]
                latency_s[d] = (end_s[c] + host_s[d]) - t_gen_s[f]
                latency_group[d] = g
                n_delivered[f] += 1
                host_at = d
                d += 1
            if keep[f]:
                kept_at[k], kept_frame[k], kept_host[k] = c, f, host_at
                k += 1
            c += 1
    hops = np.zeros(n_groups * len(HOPS) * len(edges_s), np.int64)
    _count_hops(hops, group, ACCESS, access_s, edges_s)
    _count_hops(hops, group, AIRTIME, airtime_s, edges_s)
    _count_hops(hops, latency_group, PROPAGATION, propagation_s, edges_s)
    _count_hops(hops, latency_group, HOST, host_s, edges_s)
    _count_hops(hops, latency_group, E2E, latency_s, edges_s)
    hops = hops.reshape((n_groups, len(HOPS), len(edges_s)))
    hops_n = hops.sum(axis=2)
    return (
        reception_counts, hops, hops_n, receptions, outcomes, latency_s, latency_group, n_delivered, kept_at,
        kept_frame, kept_host,
    )  # fmt: skip
