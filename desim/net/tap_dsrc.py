"""A run of consecutive DsrcFrames of a tap block as arrays: their rows, counts and hops built at once.

A DsrcFrame stands for a Transmitted, a Receptions and two Hops (desim.net.batches); the rows built here
are those tap_rows would build from them, in the same order (a frame's transmission row, then its
reception rows if the record level keeps them; its access and airtime hops, then its receivers'
propagation and host hops if kept), with one array operation per column for the whole run instead of
Python work per frame. A frame's rows are placed by a mask: the rows every frame has (its transmission,
its shared hops) at its first rows, the kept ones after them, both in frame order.
"""

import numpy as np

from desim.net.batches import DsrcFrame
from desim.net.frames import DELIVERED
from desim.net.tap_rows import Vocabulary, nullable
from desim.recorder import Coded

_FLOAT_COLUMNS = ("t_arrival_s", "distance_m", "rx_power_dbm", "sinr_db", "latency_s")


class DsrcRun:
    """Consecutive DsrcFrames and, per frame, whether the record level keeps its per-receiver rows."""

    def __init__(self, frames: list[DsrcFrame], keep: np.ndarray):
        self.frames, self.keep = frames, keep
        aired = [f.aired for f in frames]
        self.messages = [a.frame.message for a in aired]
        self.n_candidates = np.fromiter((len(a.candidates) for a in aired), np.int64, len(frames))
        self.n_delivered = np.fromiter((len(f.delivered) for f in frames), np.int64, len(frames))
        self.streams = [
            (m.cls, m.simulated, "dsrc", f.aired.channel, f.relay)
            for m, f in zip(self.messages, frames, strict=True)
        ]
        """Each frame's key in the online aggregates: (cls, simulated, path, channel, relay)."""

    def arrival_s(self, frames: list[DsrcFrame]) -> list[np.ndarray]:
        """Each frame's arrival per candidate: at the host where accepted, else the frame's end there."""
        out = []
        for f in frames:
            arrival_s = f.aired.arrival_s.copy()
            arrival_s[f.delivered] += f.host_s
            out.append(arrival_s)
        return out

    def hop_values(self) -> dict[tuple, dict[str, np.ndarray]]:
        """stream -> hop -> the run's latencies of that hop (access and airtime per frame; propagation
        and host per accepted reception), for the latency histograms."""
        by_stream: dict[tuple, list[int]] = {}
        for i, stream in enumerate(self.streams):
            by_stream.setdefault(stream, []).append(i)
        out = {}
        for stream, idx in by_stream.items():
            frames = [self.frames[i].aired for i in idx]
            hops = {
                "access": np.array([a.t_start_s - a.frame.t_enqueue_s for a in frames]),
                "airtime": np.array([a.t_end_s - a.t_start_s for a in frames]),
            }
            accepted = [self.frames[i] for i in idx if self.n_delivered[i]]
            if accepted:
                hops["propagation"] = np.concatenate(
                    [f.aired.arrival_s[f.delivered] - f.aired.t_end_s for f in accepted]
                )
                hops["host"] = np.concatenate([f.host_s for f in accepted])
            out[stream] = hops
        return out

    def message_rows(self, vocab: Vocabulary) -> dict[str, object]:
        """`messages` columns (tap_rows.message_rows of the frames' Transmitted and kept Receptions)."""
        n_rx = np.where(self.keep, self.n_candidates, 0)
        per_frame = n_rx + 1
        total = int(per_frame.sum())
        tx_row = np.zeros(total, bool)
        tx_row[np.cumsum(per_frame) - per_frame] = True
        kept = [self.frames[i] for i in np.flatnonzero(n_rx).tolist()]
        kept_messages = [f.aired.frame.message for f in kept]

        def per_row(tx_value, parts: list[np.ndarray], dtype) -> np.ndarray:
            column = np.full(total, tx_value, dtype)
            if parts:
                column[~tx_row] = np.concatenate(parts)
            return column

        arrival_s = self.arrival_s(kept)
        delivered = [f.outcome == DELIVERED for f in kept]
        floats = {
            "t_arrival_s": [np.where(d, t, np.nan) for d, t in zip(delivered, arrival_s, strict=True)],
            "distance_m": [f.aired.distance_m for f in kept],
            "rx_power_dbm": [f.aired.rx_power_dbm for f in kept],
            "sinr_db": [f.aired.sinr_db for f in kept],
            "latency_s": [
                np.where(d, t - m.t_gen_s, np.nan)
                for d, t, m in zip(delivered, arrival_s, kept_messages, strict=True)
            ],
        }
        receivers = [vocab.receivers(Coded(f.aired.candidates, f.ids)) for f in kept]
        outcomes = [vocab.outcome_codes[f.outcome] for f in kept]
        m, frames = self.messages, self.frames

        def repeat(values, dtype) -> np.ndarray:
            return np.repeat(np.array(values, dtype), per_frame)

        def strings(values) -> Coded:
            return vocab.column(np.repeat(vocab.codes(values), per_frame))

        return {
            "msg_id": repeat([x.msg_id for x in m], np.int64),
            "cls": strings([x.cls for x in m]),
            "path": vocab.column(np.full(total, vocab.code("dsrc"), np.int64)),
            "channel": repeat([f.aired.channel for f in frames], np.int16),
            "event": vocab.column(np.where(tx_row, vocab.code("tx"), vocab.code("rx"))),
            "sender": strings([x.sender_id for x in m]),
            "receiver": vocab.column(per_row(vocab.code(""), receivers, np.int64)),
            "resolution": strings([x.resolution for x in m]),
            "t_gen_s": repeat([x.t_gen_s for x in m], float),
            "t_start_s": repeat([f.aired.t_start_s for f in frames], float),
            "payload_bytes": repeat([len(x.payload) for x in m], np.int32),
            "frame_bytes": repeat([f.aired.frame.mpdu_bytes for f in frames], np.int32),
            "outcome": vocab.column(per_row(vocab.code("sent"), outcomes, np.int64)),
            "relay": strings([f.relay for f in frames]),
            "simulated": repeat([x.simulated for x in m], bool),
        } | {name: nullable(per_row(np.nan, floats[name], float), tx_row) for name in _FLOAT_COLUMNS}

    def latency_rows(self, vocab: Vocabulary) -> dict[str, object]:
        """`latency` columns (tap_rows.latency_rows of the frames' shared hops and kept receiver hops)."""
        n_kept = np.where(self.keep, self.n_delivered, 0)
        per_frame = 2 + 2 * n_kept
        total = int(per_frame.sum())
        shared = np.zeros(total, bool)
        first = np.cumsum(per_frame) - per_frame
        shared[first] = shared[first + 1] = True
        kept = [self.frames[i] for i in np.flatnonzero(n_kept).tolist()]
        access, airtime = vocab.code("access"), vocab.code("airtime")
        propagation, host = vocab.code("propagation"), vocab.code("host")
        hop = np.empty(total, np.int64)
        hop[shared] = np.tile(np.array([access, airtime], np.int64), len(self.frames))
        receiver = np.full(total, vocab.code(""), np.int64)
        latency_s = np.empty(total)
        latency_s[shared] = np.array(
            [
                (a.t_start_s - a.frame.t_enqueue_s, a.t_end_s - a.t_start_s)
                for a in (f.aired for f in self.frames)
            ]
        ).ravel()
        if kept:
            k = [len(f.delivered) for f in kept]
            hop[~shared] = np.concatenate([np.repeat(np.array([propagation, host], np.int64), n) for n in k])
            codes = [vocab.receivers(Coded(f.aired.candidates[f.delivered], f.ids)) for f in kept]
            receiver[~shared] = np.concatenate([np.concatenate((c, c)) for c in codes])
            latency_s[~shared] = np.concatenate(
                [np.concatenate((f.aired.arrival_s[f.delivered] - f.aired.t_end_s, f.host_s)) for f in kept]
            )
        return {
            "msg_id": np.repeat(np.array([x.msg_id for x in self.messages], np.int64), per_frame),
            "path": vocab.column(np.full(total, vocab.code("dsrc"), np.int64)),
            "receiver": vocab.column(receiver),
            "hop": vocab.column(hop),
            "latency_s": latency_s,
        }
