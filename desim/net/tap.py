"""The recording tap of the radio: the `messages` and `latency` tables and the radio keys of summary.json.

Every element of the radio pipeline puts what it did into the tap (Transmitted, Receptions, Hops from
desim.net.batches; the DSRC reception one DsrcFrame per ended frame, which stands for one of each, or
one DsrcFrames for many journaled ones); the tap alone writes rows and keeps the counters.

messages: one row per transmission (event "tx") and per candidate reception (event "rx"):
msg_id, cls, path (dsrc/cellular), channel (178, 172... or 0 for cellular), event, sender,
receiver ("" on tx rows), resolution (full/low), t_gen_s, t_start_s, t_arrival_s (rx, when
delivered), payload_bytes, frame_bytes, distance_m, rx_power_dbm, sinr_db, outcome, latency_s.
latency: per hop of every delivered message: msg_id, path, receiver ("" for hops before the
receivers part), hop (access, airtime, propagation, host, uplink, cloud, cloud_to_cloud, downlink), latency_s.
messages.simulated marks simulated BSMs (thesis 6.2.2: cls "bsm", sent by an AV for a vehicle it tracks).

Summary: bsm_tx, bsm_rx, pdr_cch and latency_cch_* count real BSMs only, cellular_tx / cellular_rx real
messages only; simulated_bsm_tx / simulated_bsm_rx count the simulated BSMs sent / delivered on DSRC.
The rx_<outcome> counts are over every candidate reception of every message, simulated ones included.

Record level (output.receptions, desim.net.record_level): the per-receiver rows (messages event "rx",
latency rows with a receiver) are written for every message, a hash-chosen sample of them, or none.
The counters, the summary keys and the online aggregates (desim.net.reception_stats: tables
reception_counts and latency_histograms, written by finish()) see every reception at every level.
The summary's latency quantiles are exact while a class has at most EXACT_LATENCIES delivered
receptions, then read from its latency histogram (bounded memory; error within one bin, 4.7 %).
"""

import numpy as np
import pyarrow as pa

from desim.net.batches import DsrcFrame, DsrcFrames, Hops, Receptions, Transmitted
from desim.net.frames import DELIVERED, OUTCOMES, QUEUE_DROP
from desim.net.reception_stats import (
    END_TO_END,
    LATENCY_HISTOGRAMS_SCHEMA,
    RECEPTION_COUNTS_SCHEMA,
    LatencyHistograms,
    ReceptionCounts,
)
from desim.net.record_level import RecordLevel
from desim.net.tap_dsrc import HOPS, DsrcRun
from desim.net.tap_rows import Vocabulary, latency_rows, message_rows

MESSAGES_SCHEMA = {
    "msg_id": pa.int64(),
    "cls": pa.string(),
    "path": pa.string(),
    "channel": pa.int16(),
    "event": pa.string(),
    "sender": pa.string(),
    "receiver": pa.string(),
    "resolution": pa.string(),
    "t_gen_s": pa.float64(),
    "t_start_s": pa.float64(),
    "t_arrival_s": pa.float64(),
    "payload_bytes": pa.int32(),
    "frame_bytes": pa.int32(),
    "distance_m": pa.float64(),
    "rx_power_dbm": pa.float64(),
    "sinr_db": pa.float64(),
    "outcome": pa.string(),
    "latency_s": pa.float64(),
    "relay": pa.string(),
    "simulated": pa.bool_(),
}
LATENCY_SCHEMA = {
    "msg_id": pa.int64(),
    "path": pa.string(),
    "receiver": pa.string(),
    "hop": pa.string(),
    "latency_s": pa.float64(),
}
BLOCK_RECORDS = 1024
"""Records put before their rows are written and their receptions counted, together (our choice: about
half a second of a dense 200-vehicle road, a few MB; a DsrcFrame is one record, a DsrcFrames one per
frame)."""
ALL = RecordLevel(level="all")
EXACT_LATENCIES = 2_000_000
"""Delivered latencies kept per counting class for exact summary quantiles (16 MB; our choice)."""


def kind_of(message) -> str:
    """Counting class of a message: its class, or "simulated_bsm" for a simulated BSM."""
    return "simulated_bsm" if message.simulated else message.cls


class RecordingTap:
    """put(record): writes the rows of a Transmitted, Receptions or Hops and keeps the summary's counters."""

    def __init__(self, recorder, pdr_range_m: float, level: RecordLevel = ALL):
        self.pdr_range_m, self.level, self.recorder = pdr_range_m, level, recorder
        self.messages = recorder.table("messages", MESSAGES_SCHEMA)
        self.latency = recorder.table("latency", LATENCY_SCHEMA)
        self.reception_counts, self.histograms = ReceptionCounts(), LatencyHistograms()
        self.tx = {
            (cls, path): 0 for cls in ("bsm", "superframe", "simulated_bsm") for path in ("dsrc", "cellular")
        }
        self.rx_delivered = dict.fromkeys(self.tx, 0)
        self.rx_candidates = dict.fromkeys(self.tx, 0)
        self.pdr_counts = {k: [0, 0] for k in self.tx}  # [delivered, candidates] within pdr_range_m
        self.latencies_s: dict[tuple[str, str], list[np.ndarray] | None] = {k: [] for k in self.tx}
        """Delivered latencies per counting class while at most EXACT_LATENCIES, then None."""
        self._n_latencies = dict.fromkeys(self.tx, 0)
        self.outcome_counts = np.zeros(len(OUTCOMES), dtype=np.int64)
        self._block: list[Transmitted | Receptions | Hops | DsrcFrame | DsrcFrames] = []
        """Records put since the last drain, in order: counted and written together at the next drain."""
        self._block_records = 0
        self._vocabulary = Vocabulary()
        self.settle = _nothing
        """Called before a record is put or the block drained: completes the frame ends deferred until
        then, whose records come first (desim.net.dsrc_reception.DsrcReception.complete)."""

    def add_class(self, cls: str) -> None:
        """Count an application's message class (its rows are written like any other; desim.apps)."""
        for path in ("dsrc", "cellular"):
            key = (cls, path)
            self.tx.setdefault(key, 0)
            self.rx_delivered.setdefault(key, 0)
            self.rx_candidates.setdefault(key, 0)
            self.pdr_counts.setdefault(key, [0, 0])
            self.latencies_s.setdefault(key, [])
            self._n_latencies.setdefault(key, 0)

    def put(self, record: Transmitted | Receptions | Hops | DsrcFrame | DsrcFrames) -> None:
        self.settle()
        self._block.append(record)
        self._block_records += len(record.frames) if type(record) is DsrcFrames else 1
        if self._block_records >= BLOCK_RECORDS:
            self.drain()

    def drain(self) -> None:
        """Count and write the records put since the last drain, in order. Consecutive DsrcFrame and
        DsrcFrames records are one run (desim.net.tap_dsrc), its rows and counts built at once; other
        records one by one."""
        self.settle()
        block, self._block, self._block_records = self._block, [], 0
        start = 0
        for i in range(len(block) + 1):
            if i == len(block) or _is_dsrc(block[i]) != _is_dsrc(block[start]):
                if i > start:
                    segment = block[start:i]
                    if _is_dsrc(segment[0]):
                        frames = [f for r in segment for f in (r.frames if type(r) is DsrcFrames else (r,))]
                        self._dsrc_run(DsrcRun.of_records(segment, self._keeps(frames)))
                    else:
                        self._records(segment)
                start = i

    def _keeps(self, frames: list) -> np.ndarray:
        return self.level.keeps_all([f.message.msg_id for f in frames])

    def _dsrc_run(self, run: DsrcRun) -> None:
        """Count and write a run of ended DSRC frames: its counts in one compiled pass (DsrcRun.tally, per
        stream), its rows by array operations (desim.net.tap_dsrc)."""
        for m, relay in zip(run.messages, run.relays, strict=True):
            if not relay:
                self.tx[(kind_of(m), "dsrc")] += 1
        streams: dict[tuple, int] = {}
        group = np.fromiter(
            (streams.setdefault(s, len(streams)) for s in run.streams), np.int64, len(run.streams)
        )
        t = run.tally(group, len(streams), self.pdr_range_m)
        self.outcome_counts += t.outcomes
        for stream, g in streams.items():
            for h, hop in enumerate(HOPS):
                if t.hops_n[g, h]:
                    self.histograms.add_counts(stream, hop, t.hops[g, h])
            candidates, delivered, delivered_in_range, in_range = t.receptions[g].tolist()
            if not candidates:
                continue
            self.reception_counts.add_counts(stream, t.reception_counts[g])
            cls, simulated, _, _, relay = stream
            if relay:
                continue
            key = ("simulated_bsm" if simulated else cls, "dsrc")
            self.rx_candidates[key] += candidates
            self.rx_delivered[key] += delivered
            self._keep_latencies(key, t.latency_s if len(streams) == 1 else t.latency_s[t.latency_group == g])
            self.pdr_counts[key][0] += delivered_in_range
            self.pdr_counts[key][1] += in_range
        self.messages.extend(**run.message_rows(self._vocabulary, t))
        self.latency.extend(**run.latency_rows(self._vocabulary, t))

    def _records(self, block: list[Transmitted | Receptions | Hops]) -> None:
        """Count and write other records one by one (cellular, queue drops)."""
        rows: list[Transmitted | Receptions] = []
        """Records whose `messages` rows are written, in order."""
        rx: list[Receptions] = []
        """Candidate receptions to count."""
        hops: list[Hops] = []
        """Records whose `latency` rows are written, in order."""
        keeps = self.level.keeps
        for r in block:
            kind = type(r)
            if kind is Transmitted:
                self._transmission(r, rows)
            elif kind is Receptions:
                if len(r.receivers):
                    rx.append(r)
                    if keeps(r.message.msg_id):
                        rows.append(r)
            else:
                self._hops(
                    r, hops, (isinstance(r.receiver, str) and r.receiver == "") or keeps(r.message.msg_id)
                )
        if rx:
            self._count(
                [_stream(r) for r in rx],
                np.fromiter((len(r.outcome) for r in rx), np.int64, len(rx)),
                np.concatenate([r.outcome for r in rx]),
                np.fromiter((r.message.t_gen_s for r in rx), float, len(rx)),
                np.concatenate([r.arrival_s for r in rx]),
                np.concatenate([_distance(r) for r in rx]),
            )
        if rows:
            self.messages.extend(**message_rows(rows, self._vocabulary))
        if hops:
            self.latency.extend(**latency_rows(hops, self._vocabulary))

    def _transmission(self, t: Transmitted, rows: list) -> None:
        """One transmission (a relayed one is recorded but not counted); a queue drop is also the fate of
        the frame (outcome count queue_drop)."""
        if not t.relay:
            self.tx[(kind_of(t.message), t.path)] += 1
        if t.outcome == "queue_drop":
            self.outcome_counts[QUEUE_DROP] += 1
        rows.append(t)

    def _hops(self, h: Hops, rows: list, write: bool) -> None:
        """Latency hops: per receiver (arrays aligned with a receiver list), or one value each; every hop
        goes into the histograms, its rows only if `write` (the record level keeps the per-receiver ones
        of the message)."""
        stream = _stream(h)
        for hop, latency_s in h.hops.items():
            self.histograms.add(stream, hop, latency_s)
        if write:
            rows.append(h)

    def _count(self, streams: list[tuple], n: np.ndarray, outcome, t_gen_s, arrival_s, distance_m) -> None:
        """The counters and online aggregates of candidate receptions, per stream: `streams` and `n` per
        record (its stream and its number of receptions), `t_gen_s` its generation time; `outcome`,
        `arrival_s` (host arrival where delivered) and `distance_m` per reception, records in order."""
        self.outcome_counts += np.bincount(outcome, minlength=len(OUTCOMES))
        groups: dict[tuple, int] = {}
        group = np.fromiter((groups.setdefault(s, len(groups)) for s in streams), np.int64, len(streams))
        row_group = np.repeat(group, n)
        t_gen_s = np.repeat(t_gen_s, n)
        delivered = outcome == DELIVERED
        latency_s = np.where(delivered, arrival_s - t_gen_s, np.nan)
        for stream, g in groups.items():
            rows = row_group == g if len(groups) > 1 else slice(None)  # one stream: every row, no copies
            cls, simulated, path, _, relay = stream
            d, o = distance_m[rows], outcome[rows]
            ok = delivered[rows]
            delivered_latency_s = latency_s[rows][ok]
            self.reception_counts.add(stream, d, o)
            self.histograms.add(stream, END_TO_END, delivered_latency_s)
            if relay:
                continue
            key = ("simulated_bsm" if simulated else cls, path)
            self.rx_candidates[key] += len(o)
            self.rx_delivered[key] += int(np.count_nonzero(ok))
            self._keep_latencies(key, delivered_latency_s)
            if path == "dsrc":
                in_range = d <= self.pdr_range_m
                self.pdr_counts[key][0] += int(np.count_nonzero(ok & in_range))
                self.pdr_counts[key][1] += int(np.count_nonzero(in_range))

    def _keep_latencies(self, key: tuple[str, str], latency_s: np.ndarray) -> None:
        kept = self.latencies_s[key]
        if kept is None:
            return
        self._n_latencies[key] += latency_s.size
        if self._n_latencies[key] > EXACT_LATENCIES:
            self.latencies_s[key] = None  # from now on the summary reads the histogram
        else:
            kept.append(latency_s)

    def summary(self, cbr_cch_mean: float | None) -> dict[str, object]:
        self.drain()

        def pdr(key):
            delivered, n = self.pdr_counts[key]
            return round(delivered / n, 6) if n else None

        def quantiles_ms(keys, qs):
            if any(self.latencies_s[k] is None for k in keys):
                values_s = [self.histograms.quantile_s(self._direct_streams(keys), q) for q in qs]
                return [None if v is None else round(v * 1e3, 3) for v in values_s]
            values = np.concatenate([v for k in keys for v in self.latencies_s[k]] or [np.empty(0)])
            if not values.size:
                return [None] * len(qs)
            return [round(float(v) * 1e3, 3) for v in np.quantile(values, qs)]  # one selection for all

        cell = [("bsm", "cellular"), ("superframe", "cellular")]
        cch_p50_ms, cch_p99_ms = quantiles_ms([("bsm", "dsrc")], [0.5, 0.99])
        return {
            "bsm_tx": self.tx[("bsm", "dsrc")],
            "bsm_rx": self.rx_delivered[("bsm", "dsrc")],
            "pdr_cch": pdr(("bsm", "dsrc")),
            "superframe_tx": self.tx[("superframe", "dsrc")],
            "superframe_rx": self.rx_delivered[("superframe", "dsrc")],
            "pdr_sch": pdr(("superframe", "dsrc")),
            "cbr_cch_mean": None if cbr_cch_mean is None else round(cbr_cch_mean, 6),
            "latency_cch_p50_ms": cch_p50_ms,
            "latency_cch_p99_ms": cch_p99_ms,
            "cellular_tx": sum(self.tx[k] for k in cell),
            "cellular_rx": sum(self.rx_delivered[k] for k in cell),
            "latency_cellular_p50_ms": quantiles_ms(cell, [0.5])[0],
            "simulated_bsm_tx": self.tx[("simulated_bsm", "dsrc")],
            "simulated_bsm_rx": self.rx_delivered[("simulated_bsm", "dsrc")],
            **{f"rx_{name}": int(count) for name, count in zip(OUTCOMES, self.outcome_counts, strict=True)},
        }

    def _direct_streams(self, keys: list[tuple[str, str]]) -> list:
        """The end-to-end histogram keys of direct receptions of counting classes `keys`."""
        kinds = set(keys)
        return [
            (stream, hop)
            for stream, hop in self.histograms.counts
            if hop == END_TO_END
            and not stream[4]
            and ("simulated_bsm" if stream[1] else stream[0], stream[2]) in kinds
        ]

    def finish(self) -> None:
        """Write the rows still in the block and the online aggregates (tables reception_counts and
        latency_histograms)."""
        self.drain()
        self.reception_counts.write(self.recorder.table("reception_counts", RECEPTION_COUNTS_SCHEMA))
        self.histograms.write(self.recorder.table("latency_histograms", LATENCY_HISTOGRAMS_SCHEMA))


def _nothing() -> None:
    pass


def _is_dsrc(record) -> bool:
    """Whether a record is one or more ended DSRC frames (a run of them is counted and written at once)."""
    kind = type(record)
    return kind is DsrcFrame or kind is DsrcFrames


def _distance(r: Receptions) -> np.ndarray:
    """The receptions' distances, NaN where the path has none (cellular)."""
    return np.full(len(r.outcome), np.nan) if r.distance_m is None else r.distance_m


def _stream(r: Receptions | Hops) -> tuple:
    """The record's key in the online aggregates: (cls, simulated, path, channel, relay)."""
    return (r.message.cls, r.message.simulated, r.path, r.channel, r.relay)
