"""A run of consecutive DsrcFrames of a tap block as arrays: their rows, counts and hops built at once.

A DsrcFrame stands for a Transmitted, a Receptions and two Hops (desim.net.batches); the rows built here
are those tap_rows would build from them, in the same order (a frame's transmission row, then its
reception rows if the record level keeps them; its access and airtime hops, then its receivers'
propagation and host hops if kept). The run reads each frame's scalars in one pass and concatenates its
per-candidate arrays once; every column is then one array operation over the whole run (a frame's rows
placed by masks and offsets), not numpy calls per frame.
"""

import numpy as np

from desim.net.batches import DsrcFrame, DsrcFrames
from desim.net.frames import DELIVERED, Frame
from desim.net.tap_rows import Vocabulary, nullable
from desim.recorder import Coded

_FLOAT_COLUMNS = ("t_arrival_s", "distance_m", "rx_power_dbm", "sinr_db", "latency_s")


def _joined(parts: list[np.ndarray], dtype) -> np.ndarray:
    return np.concatenate(parts) if parts else np.zeros(0, dtype)


class DsrcRun:
    """Consecutive ended DSRC frames and, per frame, whether the record level keeps its per-receiver rows
    (`of_records`: from DsrcFrame and DsrcFrames records).

    Per frame (F): messages, streams, n_candidates, n_delivered, the times; per candidate (C, frames in
    order): frame index, outcome, arrival at the host where accepted (else the frame's end there),
    distance, and for the kept frames' candidates their device, power and SINR; per accepted
    reception: host latency."""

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
        self.n_candidates = np.asarray(n_cand, np.int64)
        self.access_s, self.airtime_s = self.t_start_s - t_enqueue_s, self.t_end_s - self.t_start_s
        self.frame_of = np.repeat(np.arange(len(frames)), self.n_candidates)
        self.kept = keep[self.frame_of]
        """Per candidate: its frame's per-receiver rows are kept."""
        self.outcome, self.distance_m = outcome, distance_m
        self.delivered = self.outcome == DELIVERED
        self.n_delivered = np.bincount(self.frame_of[self.delivered], minlength=len(frames))
        kept = self.kept
        self.kept_candidates, self.kept_rx_power_dbm, self.kept_sinr_db = (
            (candidates, rx_power_dbm, sinr_db)
            if kept.all()
            else (candidates[kept], rx_power_dbm[kept], sinr_db[kept])
        )
        """Of the kept candidates only (those where `kept`)."""
        self.host_s = host_s
        """Per accepted reception (candidates where `delivered`, in order)."""
        self.end_s = end_s
        """The frame's end at each candidate (propagation included)."""
        self.arrival_s = self.end_s.copy()
        self.arrival_s[self.delivered] += self.host_s

    @classmethod
    def of_records(cls, records: list[DsrcFrame | DsrcFrames], keep: np.ndarray) -> "DsrcRun":
        """The frames of consecutive records (a DsrcFrame is one, a DsrcFrames many; `keep` per frame):
        each record's scalars read in one pass, the per-candidate arrays concatenated once (the kept
        frames' receivers, powers and SINRs then taken in one gather); one DsrcFrames: its arrays as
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

    def hop_values(self) -> dict[tuple, dict[str, np.ndarray]]:
        """stream -> hop -> the run's latencies of that hop (access and airtime per frame; propagation
        and host per accepted reception), for the latency histograms."""
        by_stream: dict[tuple, int] = {}
        group = np.fromiter(
            (by_stream.setdefault(s, len(by_stream)) for s in self.streams), np.int64, len(self.streams)
        )
        accepted_group = group[self.frame_of[self.delivered]]
        propagation_s = self.end_s[self.delivered] - self.t_end_s[self.frame_of[self.delivered]]
        if len(by_stream) == 1:  # one stream: every frame and accepted reception, no masks
            hops = {"access": self.access_s, "airtime": self.airtime_s}
            if len(accepted_group):
                hops |= {"propagation": propagation_s, "host": self.host_s}
            return {self.streams[0]: hops}
        out = {}
        for stream, g in by_stream.items():
            frames = group == g
            hops = {"access": self.access_s[frames], "airtime": self.airtime_s[frames]}
            accepted = accepted_group == g
            if accepted.any():
                hops["propagation"] = propagation_s[accepted]
                hops["host"] = self.host_s[accepted]
            out[stream] = hops
        return out

    def message_rows(self, vocab: Vocabulary) -> dict[str, object]:
        """`messages` columns (tap_rows.message_rows of the frames' Transmitted and kept Receptions)."""
        n_rx = np.where(self.keep, self.n_candidates, 0)
        per_frame = n_rx + 1
        total = int(per_frame.sum())
        tx_row = np.zeros(total, bool)
        tx_row[np.cumsum(per_frame) - per_frame] = True
        kept = self.kept
        delivered = self.delivered[kept]
        arrival_s = self.arrival_s[kept]
        t_gen_s = self.t_gen_s[self.frame_of[kept]]
        floats = {
            "t_arrival_s": np.where(delivered, arrival_s, np.nan),
            "distance_m": self.distance_m[kept],
            "rx_power_dbm": self.kept_rx_power_dbm,
            "sinr_db": self.kept_sinr_db,
            "latency_s": np.where(delivered, arrival_s - t_gen_s, np.nan),
        }
        receivers = vocab.receivers(Coded(self.kept_candidates, self.ids))
        outcomes = vocab.outcome_codes[self.outcome[kept]]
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

    def latency_rows(self, vocab: Vocabulary) -> dict[str, object]:
        """`latency` columns (tap_rows.latency_rows of the frames' shared hops and kept receiver hops):
        per frame its access and airtime rows, then, if kept, its propagation rows and its host rows."""
        n_kept = np.where(self.keep, self.n_delivered, 0)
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
        accepted_frame = self.frame_of[self.delivered]
        kept = self.keep[accepted_frame]
        if kept.any():
            frame = accepted_frame[kept]
            k = n_kept[frame]
            rank = np.arange(len(frame)) - (np.cumsum(n_kept) - n_kept)[frame]
            at_propagation = first[frame] + 2 + rank
            at_host = at_propagation + k
            hop[at_propagation], hop[at_host] = propagation, host
            codes = vocab.receivers(Coded(self.kept_candidates[self.delivered[self.kept]], self.ids))
            receiver[at_propagation], receiver[at_host] = codes, codes
            latency_s[at_propagation] = (self.end_s[self.delivered] - self.t_end_s[accepted_frame])[kept]
            latency_s[at_host] = self.host_s[kept]
        return {
            "msg_id": np.repeat(np.array([x.msg_id for x in self.messages], np.int64), per_frame),
            "path": vocab.column(np.full(total, vocab.code("dsrc"), np.int64)),
            "receiver": vocab.column(receiver),
            "hop": vocab.column(hop),
            "latency_s": latency_s,
        }
