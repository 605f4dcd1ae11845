"""The tap's block path for DSRC frames (desim.net.tap_dsrc) against its record-by-record path.

A DsrcFrame stands for a Transmitted, a Receptions and two Hops; putting the frames, or the records they
stand for, must give the same `messages` and `latency` rows in the same order, the same counters and
the same online aggregates, at every record level, with other records (cellular, queue drops) between
the frames. Random frames: candidates, outcomes, hosts, relays, simulated BSMs, frames with no
candidate or no delivery.
"""

import numpy as np
import pytest

from desim.net.batches import Aired, DsrcFrame, Hops, Receptions, Transmitted
from desim.net.frames import DELIVERED, OUTCOMES, Frame, Message
from desim.net.record_level import RecordLevel
from desim.net.tap import RecordingTap
from desim.recorder import Coded, Recorder

IDS = [f"v{i}" for i in range(40)]


def _frames(rng: np.random.Generator, n: int) -> list:
    """DsrcFrames with, every few frames, a cellular reception or a queue drop between them."""
    records = []
    for k in range(n):
        cls = ("bsm", "superframe")[k % 3 == 0]
        message = Message(k, cls, IDS[k % 7], 0.1 * k, bytes(40 + k % 5), ("full", "low")[k % 4 == 1])
        if cls == "bsm" and k % 10 == 7:
            message.simulated_for = f"{IDS[k % 7]}/track{k}"  # a simulated BSM (counted apart)
        sender = k % 7
        n_cand = 0 if k % 11 == 5 else int(rng.integers(1, 30))
        cand = np.sort(rng.choice(np.arange(7, 40), n_cand, replace=False))
        outcome = rng.choice(len(OUTCOMES), n_cand, p=None).astype(np.int8)
        outcome[rng.random(n_cand) < 0.6] = DELIVERED
        if k % 13 == 4:
            outcome[:] = 1  # none delivered
        t_start = 0.1 * k + 1e-4 * rng.random()
        frame = Frame(
            message, sender, ("cch", "sch")[cls == "superframe"], "AC_BE", 60 + k % 5, t_start - 1e-3
        )
        distance = rng.uniform(1.0, 900.0, n_cand)
        aired = Aired(
            frame,
            t_start,
            t_start + 4e-4,
            (178, 172)[cls == "superframe"],
            cand,
            outcome,
            t_start + 4e-4 + distance / 3e8,
            distance,
            -60.0 - distance / 20,
            -61.0 - distance / 20,
            rng.normal(10.0, 5.0, n_cand),
        )
        delivered = np.flatnonzero(outcome == DELIVERED)
        host = rng.uniform(1e-4, 2e-3, len(delivered))
        records.append(DsrcFrame(aired, outcome, delivered, host, IDS, ("", "v3")[k % 9 == 2]))
        if k % 5 == 3:
            cell = Message(10_000 + k, "superframe", IDS[k % 7], 0.1 * k, bytes(30))
            records.append(Transmitted(cell, "cellular", 0, 0.1 * k, 30, 30))
            records.append(
                Receptions(
                    cell,
                    "cellular",
                    0,
                    0.1 * k,
                    ["v20", "v21"],
                    np.array([0, 11], np.int8),
                    np.array([0.1 * k + 0.05, np.nan]),
                    30,
                    30,
                )  # fmt: skip
            )
            records.append(Hops(cell, "cellular", "v20", {"uplink": 0.02, "host": 0.001}))
        if k % 8 == 6:
            records.append(Transmitted(message, "dsrc", 178, 0.1 * k, 40, 60, outcome="queue_drop"))
    return records


def _expanded(records: list) -> list:
    """The records a DsrcFrame stands for (desim.net.batches.DsrcFrame), in its order."""
    out = []
    for r in records:
        if type(r) is not DsrcFrame:
            out.append(r)
            continue
        a, message, n_bytes = r.aired, r.aired.frame.message, len(r.aired.frame.message.payload)
        arrival_s = a.arrival_s.copy()
        arrival_s[r.delivered] += r.host_s
        mpdu = a.frame.mpdu_bytes
        out.append(Transmitted(message, "dsrc", a.channel, a.t_start_s, n_bytes, mpdu, relay=r.relay))
        out.append(
            Receptions(
                message,
                "dsrc",
                a.channel,
                a.t_start_s,
                Coded(a.candidates, r.ids),
                r.outcome,
                arrival_s,
                n_bytes,
                mpdu,
                a.distance_m,
                a.rx_power_dbm,
                a.sinr_db,
                relay=r.relay,
            )  # fmt: skip
        )
        shared = {"access": a.t_start_s - a.frame.t_enqueue_s, "airtime": a.t_end_s - a.t_start_s}
        out.append(Hops(message, "dsrc", "", shared, a.channel, r.relay))
        if len(r.delivered):
            hops = {"propagation": a.arrival_s[r.delivered] - a.t_end_s, "host": r.host_s}
            receivers = Coded(a.candidates[r.delivered], r.ids)
            out.append(Hops(message, "dsrc", receivers, hops, a.channel, r.relay))
    return out


def _run(records: list, level: RecordLevel):
    recorder = Recorder()
    tap = RecordingTap(recorder, 300.0, level)
    for r in records:
        tap.put(r)
    tap.finish()
    summary = tap.summary(None)
    return {name: t.to_arrow() for name, t in recorder.tables.items()}, summary


@pytest.mark.parametrize("level", ["all", "sample", "none"])
def test_block_path_writes_what_the_records_would(level):
    records = _frames(np.random.default_rng(7), 400)
    assert sum(type(r) is DsrcFrame for r in records) == 400
    level = RecordLevel(level=level, sample_one_in=3)
    tables, summary = _run(records, level)
    expected_tables, expected_summary = _run(_expanded(records), level)
    assert summary == expected_summary
    assert tables.keys() == expected_tables.keys()
    for name, table in tables.items():
        assert table.schema == expected_tables[name].schema, name
        assert repr(table.to_pylist()) == repr(expected_tables[name].to_pylist()), name  # NaN == NaN here
    assert summary["simulated_bsm_tx"] > 0 and summary["bsm_tx"] > 0 and summary["superframe_tx"] > 0
    if level.level != "none":
        assert (tables["messages"].column("event").to_pylist().count("rx")) > 0
