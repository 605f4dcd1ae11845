"""Planned BSMs (desim.net.senders.planned_bsm) in real SUMO runs: each run is the same (every table and the
summary) as the run with the BSM schedule's own per-instant path."""

import pytest

from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.net import engine_core
from desim.net.batches import DsrcFrame, DsrcFrames, Transmitted
from desim.net.engine import ChannelEngine
from desim.net.senders.planned_bsm import PlannedBsms
from desim.net.tap import RecordingTap
from tests.golden.golden import manifest

DENSE = "scenarios/benchmarks/dense_road/dense_road.toml"


def _planned_and_not(tmp_path, monkeypatch, scenario: str, overrides: list[str]):
    """The run with plans served in the engine and again with the executor declining every plan: how
    many BSMs were planned, instants stopped (the World changed) and planned BSMs dropped at a full queue,
    and both runs' manifests (tests.golden) with the (msg_id, payload) of every BSM the tap recorded."""
    counts = {"planned": 0, "stopped": 0, "dropped": 0}
    plan, stopped, drops = ChannelEngine.plan, ChannelEngine._stopped, engine_core.drops
    sent: list[tuple[int, bytes]] = []
    put = RecordingTap.put

    def recorded(self, record):
        messages = [f.message for f in record.frames] if isinstance(record, DsrcFrames) else []
        messages += [record.aired.frame.message] if isinstance(record, DsrcFrame) else []
        messages += [record.message] if isinstance(record, Transmitted) else []
        sent.extend((m.msg_id, m.payload) for m in messages if m.cls == "bsm")
        put(self, record)

    def planned(self, bsms, *args):
        counts["planned"] += len(bsms)
        plan(self, bsms, *args)

    def stop(self, j):
        counts["stopped"] += 1
        stopped(self, j)

    def dropped(state):
        out = drops(state)
        counts["dropped"] += len(out)
        return out

    monkeypatch.setattr(ChannelEngine, "plan", planned)
    monkeypatch.setattr(ChannelEngine, "_stopped", stop)
    monkeypatch.setattr(engine_core, "drops", dropped)
    monkeypatch.setattr(RecordingTap, "put", recorded)
    config, _ = load_scenario(scenario, overrides)
    run_one(config, tmp_path / "planned")
    planned_sent, sent[:] = sorted(sent), []
    assert planned_sent  # the tap saw the BSMs
    monkeypatch.setattr(PlannedBsms, "engine", lambda self: None)
    run_one(config, tmp_path / "python")
    runs = [
        (manifest(tmp_path / name), bsms)
        for name, bsms in (("planned", planned_sent), ("python", sorted(sent)))
    ]
    return counts, *runs


@pytest.mark.parametrize(
    ("scenario", "overrides", "bsms"),
    [
        (DENSE, ["simulation.duration_s=3"], 3000),
        (
            "lane_change/setting1",
            ["simulation.duration_s=30", "roles.connected_share=0.3", "radio.preset='ns3_wave'"],
            300,
        ),
    ],
    ids=["dense_road", "ns3_wave"],
)
def test_planned_bsms_give_the_same_run(tmp_path, monkeypatch, scenario, overrides, bsms):
    """The default radio on the dense road (superframes, fusion, every BSM quiet) and the ns-3 preset
    (DCF contention) on a light road with vehicles entering and leaving (a plan of one or two BSMs)."""
    counts, planned, python = _planned_and_not(tmp_path, monkeypatch, scenario, overrides)
    assert counts["planned"] > bsms
    assert planned == python


@pytest.mark.parametrize(
    ("overrides", "seen", "at_least"),
    [
        (["simulation.step_length_s=0.05", "schedules.phase_resolution_s=0.001"], "stopped", 10),
        (
            [
                "roles.connected_share=0.7",
                "radio.cch.rate_mbps=3",
                "radio.cch.queue_limit=1",
                "radio.security='certificate'",
                "radio.certificate_bytes=2000",
            ],
            "dropped",
            1,
        ),
    ],
    ids=["sumo_steps_and_shared_instants", "queue_drops"],
)
def test_planned_bsms_stopped_or_dropped_give_the_same_run(tmp_path, monkeypatch, overrides, seen, at_least):
    """SUMO stepping twice per BSM period (a plan's instants after a step are served by the schedule
    itself) with phases on a 1 ms grid (instants of several BSMs; BSM and superframe instants at the same
    time and priority, ordered by their eids); and a channel so loaded (3 Mb/s, 2 kB certificates, every
    vehicle sending, a queue of one) that BSMs are dropped at full queues inside the engine (recorded as
    the schedule's path records them)."""
    counts, planned, python = _planned_and_not(
        tmp_path, monkeypatch, DENSE, ["simulation.duration_s=2", *overrides]
    )
    assert counts["planned"] > 1000 and counts[seen] >= at_least
    assert planned == python
