"""The report's aggregations, by hand-computed numbers on synthetic tables; discovery and rendering."""

import math

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from analysis.report import aggregate, snapshot
from analysis.report.discover import discover
from analysis.report.document import Document
from analysis.report.stats import fmt_number, fmt_spread, spread, wilson
from analysis.report.thesis import THESIS_TABLES
from desim.errors import ConfigError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def runs_frame(rows: list[dict]) -> pd.DataFrame:
    base = {
        "source": "s",
        "scenario": "lane_change/setting1",
        "experiment": "lane_change",
        "setting": 1,
        "point_label": "",
        "point": {},
        "sharing": True,
        "repetition": 0,
        "seed": 1,
    }
    return pd.DataFrame([{**base, **r} for r in rows])


def test_spread_of_three_repetitions():
    s = spread([10.0, 20.0, 30.0, None, math.nan])
    assert s["n"] == 3 and s["mean"] == 20.0 and s["std"] == pytest.approx(10.0)
    assert (s["min"], s["max"]) == (10.0, 30.0)
    assert s["ci95"] == pytest.approx(4.302653 * 10.0 / math.sqrt(3), rel=1e-6)  # t(0.975, 2) = 4.3027
    one = spread([7.0])
    assert one["n"] == 1 and one["mean"] == 7.0 and math.isnan(one["std"]) and math.isnan(one["ci95"])
    assert spread([])["n"] == 0


def test_formats():
    assert fmt_number(14000) == "14000" and fmt_number(94.02) == "94.02" and fmt_number(123.456) == "123.5"
    assert fmt_number(0.004977) == "0.00498" and fmt_number(math.nan) == "n/a" and fmt_number(None) == "n/a"
    assert fmt_spread(spread([80.0, 90.0])) == "85 ± 7.07 (80-90, n=2)"
    assert fmt_spread(spread([80.0, 90.0]), "ci") == "85 ± 63.53 (n=2)"  # 12.706 * 7.071 / sqrt(2)
    assert fmt_spread(spread([3.0])) == "3" and fmt_spread(spread([])) == "n/a"


def test_wilson_interval():
    low, high = wilson(5, 10)
    assert (low, high) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    low, high = wilson(10, 10)
    assert high == pytest.approx(1.0) and low == pytest.approx(0.7225, abs=1e-4)
    assert all(math.isnan(v) for v in wilson(0, 0))


def test_thesis_values_are_tables_2_to_4():
    assert THESIS_TABLES[("lane_change", 1)]["success_pct"] == 93.5
    assert THESIS_TABLES[("intersection", 2)]["fn_passed"] == 148.8
    assert THESIS_TABLES[("intersection", 3)]["overestimate_pct"] == 8.23
    assert THESIS_TABLES[("lane_change", 3)]["steps"] == 80000
    assert len(THESIS_TABLES) == 6 and all(len(v) == 5 for v in THESIS_TABLES.values())


def test_thesis_comparison_spreads_over_repetitions_of_sharing_runs():
    runs = runs_frame(
        [
            {
                "repetition": 0,
                "steps": 3000,
                "fn_failed": 10,
                "fn_passed": 40,
                "success_pct": 80.0,
                "overestimate_pct": 5.0,
                "success_all_pct": 20.0,
            },
            {
                "repetition": 1,
                "steps": 4000,
                "fn_failed": 4,
                "fn_passed": 36,
                "success_pct": 90.0,
                "overestimate_pct": None,
            },
            {
                "repetition": 0,
                "sharing": False,
                "steps": 1,
                "fn_failed": 50,
                "fn_passed": 0,
                "success_pct": 0.0,
                "overestimate_pct": None,
            },
        ]
    )
    t = aggregate.thesis_comparison(runs).set_index("metric")
    assert t.loc["success_pct", "mean"] == 85.0 and t.loc["success_pct", "std"] == pytest.approx(50**0.5)
    assert t.loc["success_pct", "thesis"] == 93.5 and t.loc["steps", "thesis"] == 14000
    assert t.loc["steps", "n"] == 2 and t.loc["steps", "min"] == 3000 and t.loc["steps", "max"] == 4000
    assert t.loc["overestimate_pct", "n"] == 1 and t.loc["overestimate_pct", "mean"] == 5.0
    assert t.loc["fn_failed", "mean"] == 7.0
    assert t.loc["success_all_pct", "n"] == 1 and math.isnan(t.loc["success_all_pct", "thesis"])
    assert "fn_events_all" not in t.index  # desim-only rows only where the summary has them


def test_baseline_pairs_match_seed_and_grid_point():
    runs = runs_frame(
        [
            {"repetition": 0, "seed": 11, "collisions": 1, "conflicts": 5, "min_ttc_s": 1.0},
            {
                "repetition": 0,
                "seed": 11,
                "sharing": False,
                "collisions": 2,
                "conflicts": 6,
                "min_ttc_s": 0.5,
            },
            {"repetition": 1, "seed": 12, "collisions": 0, "conflicts": 3, "min_ttc_s": 2.0},
            {
                "repetition": 1,
                "seed": 12,
                "sharing": False,
                "collisions": 1,
                "conflicts": 3,
                "min_ttc_s": 1.0,
            },
            {"repetition": 2, "seed": 13, "collisions": 9, "conflicts": 9, "min_ttc_s": 9.0},  # no partner
        ]
    )
    pairs = aggregate.baseline_pairs(runs)
    assert len(pairs) == 2
    t = aggregate.baseline_comparison(pairs).set_index("metric")
    assert t.loc["collisions", "on"]["mean"] == 0.5 and t.loc["collisions", "off"]["mean"] == 1.5
    assert t.loc["collisions", "diff"]["mean"] == -1.0 and t.loc["collisions", "diff"]["std"] == 0.0
    assert t.loc["min_ttc_s", "diff"]["mean"] == pytest.approx(0.75) and t.loc["conflicts", "pairs"] == 2


def test_sensitivity_pools_events_and_spreads_run_shares():
    dets = pd.DataFrame(
        {
            "run": ["a", "a", "a", "b", "b", "b", "b"],
            "interaction_size": [0, 1, 1, 1, 1, 1, 1],
            "verdict": ["failed", "passed", "failed", "passed", "passed", "passed", "failed"],
        }
    )
    t = aggregate.sensitivity_from_detections(dets).set_index("interaction_size")
    assert t.loc[0, "events"] == 1 and t.loc[0, "share"] == 0.0 and t.loc[0, "runs"] == 1
    assert t.loc[1, "events"] == 6 and t.loc[1, "passed"] == 4 and t.loc[1, "share"] == pytest.approx(4 / 6)
    assert t.loc[1, "run_mean"] == pytest.approx((0.5 + 0.75) / 2) and t.loc[1, "runs"] == 2


def test_sensitivity_by_seen_by_avs_where_recorded():
    dets = pd.DataFrame(
        {
            "run": "a",
            "interaction_size": [2, 2, 2],
            "seen_by_avs": [0, 1, 1],
            "verdict": ["failed", "passed", "failed"],
        }
    )
    size = aggregate.size_column(dets)
    assert size == "seen_by_avs" and aggregate.size_column(dets.drop(columns=size)) == "interaction_size"
    t = aggregate.sensitivity_from_detections(dets, size).set_index("interaction_size")
    assert t["events"].to_dict() == {0: 1, 1: 2} and t.loc[1, "share"] == 0.5


def test_sensitivity_from_summaries():
    runs = pd.DataFrame({"interaction_sensitivity": [{"0": 0.0, "2": 0.5}, {"2": 1.0}, None]})
    t = aggregate.sensitivity_from_summaries(runs).set_index("interaction_size")
    assert t.loc[2, "share"] == 0.75 and t.loc[2, "runs"] == 2 and t.loc[0, "runs"] == 1
    assert math.isnan(t.loc[2, "events"])


def test_success_over_time_bins():
    dets = pd.DataFrame(
        {"t_s": [1.0, 5.0, 12.0, 15.0, 29.0], "verdict": ["passed", "failed", "passed", "passed", "failed"]}
    )
    t = aggregate.success_over_time(dets, 10.0)
    assert t["t_s"].tolist() == [0.0, 10.0, 20.0] and t["events"].tolist() == [2, 2, 1]
    assert t["share"].tolist() == [0.5, 1.0, 0.0]
    assert aggregate.time_bin_s(250.0) == 10.0 and aggregate.time_bin_s(2000.0) == 120.0


def reception_table() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "cls": ["bsm"] * 5 + ["superframe", "bsm"],
            "path": ["dsrc"] * 6 + ["cellular"],
            "channel": [178] * 5 + [172, 0],
            "distance_m": [10.0, 20.0, 60.0, 70.0, 80.0, 30.0, np.nan],
            "outcome": [
                "delivered",
                "collision",
                "delivered",
                "delivered",
                "fading",
                "delivered",
                "delivered",
            ],
            "latency_s": [0.001, np.nan, 0.003, 0.005, np.nan, 0.002, 0.4],
        }
    )


def test_pdr_per_distance_bin():
    t = aggregate.pdr_by_distance(reception_table(), 50.0)
    bsm = t[t["cls"] == "bsm"].set_index("distance_m")
    assert bsm.loc[0.0, "candidates"] == 2 and bsm.loc[0.0, "delivered"] == 1 and bsm.loc[0.0, "pdr"] == 0.5
    assert bsm.loc[50.0, "candidates"] == 3 and bsm.loc[50.0, "pdr"] == pytest.approx(2 / 3)
    sf = t[t["cls"] == "superframe"]
    assert sf["channel"].tolist() == [172] and sf["pdr"].tolist() == [1.0]
    assert t["candidates"].sum() == 6  # the cellular reception has no distance bin


def test_pdr_over_runs_means_runs_and_pools_counts():
    per_run = pd.DataFrame(
        {
            "variant": "v",
            "cls": "bsm",
            "channel": 178,
            "distance_m": 0.0,
            "run": ["a", "b"],
            "candidates": [2, 8],
            "delivered": [1, 8],
            "pdr": [0.5, 1.0],
        }
    )
    t = aggregate.pdr_over_runs(per_run).iloc[0]
    assert t["pdr"] == 0.75 and t["runs"] == 2 and t["pooled"] == pytest.approx(0.9)
    assert t["ci95"] == pytest.approx(12.7062 * (0.5**0.5 / 2) / 2**0.5, rel=1e-4)


def test_latency_quantiles_of_delivered_receptions():
    t = aggregate.latency_quantiles(reception_table()).set_index(["cls", "path"])
    bsm = t.loc[("bsm", "dsrc")]
    assert bsm["count"] == 3 and bsm["p50_ms"] == pytest.approx(3.0) and bsm["p99_ms"] == pytest.approx(4.96)
    assert t.loc[("bsm", "cellular"), "p50_ms"] == pytest.approx(400.0)


def test_success_by_numeric_parameter_sorts_values():
    runs = runs_frame(
        [
            {"point": {"radio.cch.tx_power_dbm": 23}, "success_pct": 50.0},
            {"point": {"radio.cch.tx_power_dbm": 10}, "success_pct": 20.0},
            {"point": {"radio.cch.tx_power_dbm": 10}, "success_pct": 40.0},
            {"point": {"radio.cch.tx_power_dbm": 10}, "success_pct": 99.0, "sharing": False},
        ]
    )
    t = aggregate.success_by_parameter(runs, "radio.cch.tx_power_dbm")
    assert (
        t["value"].tolist() == [10, 23] and t["mean"].tolist() == [30.0, 50.0] and t["n"].tolist() == [2, 1]
    )


def test_pick_event_prefers_passed_with_the_largest_interaction():
    dets = pd.DataFrame(
        {
            "t_s": [1.0, 2.0, 3.0, 4.0],
            "verdict": ["failed", "passed", "passed", "failed"],
            "interaction_size": [5, 1, 2, 9],
        }
    )
    assert snapshot.pick_event(dets)["t_s"] == 3.0
    assert snapshot.pick_event(dets.iloc[[0, 3]])["t_s"] == 4.0
    assert snapshot.pick_event(dets.iloc[:0]) is None


def test_superframe_senders_in_the_window_latest_per_sender():
    rx = pd.DataFrame(
        {
            "cls": ["superframe", "superframe", "superframe", "bsm", "superframe"],
            "receiver": ["a", "a", "a", "a", "b"],
            "sender": ["s1", "s1", "s2", "s3", "s4"],
            "t_start_s": [9.0, 9.9, 5.0, 9.5, 9.5],
            "distance_m": [50.0, 60.0, 10.0, 1.0, 1.0],
            "outcome": ["fading", "delivered", "delivered", "delivered", "delivered"],
            "path": "dsrc",
        }
    )
    s = snapshot.superframe_senders(rx, "a", 10.0, 1.5)
    assert s["sender"].tolist() == ["s1"] and s["distance_m"].tolist() == [60.0]
    assert s["outcome"].tolist() == ["delivered"]


def write(folder, name, frame):
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), folder / f"{name}.parquet")


def test_snapshot_draws_a_top_view_from_a_positions_table_and_a_range_view_without(tmp_path):
    event = {
        "t_s": 10.0,
        "av": "a",
        "target": "t",
        "distance_m": 30.0,
        "kind": "missed",
        "occluded": True,
        "verdict": "passed",
        "interaction_size": 1,
        "folder": str(tmp_path),
    }
    write(
        tmp_path,
        "positions",
        pd.DataFrame(
            {
                "t_s": [9.9, 9.9, 9.9, 10.0, 10.0, 10.0],
                "vehicle_id": ["a", "t", "s", "a", "t", "s"],
                "x_m": [0.0, 30.0, -50.0, 1.0, 31.0, -49.0],
                "y_m": 0.0,
                "heading_rad": 0.0,
            }
        ),
    )
    write(
        tmp_path,
        "vehicles",
        pd.DataFrame({"vehicle_id": ["a", "t"], "length_m": [5.0, 12.0], "width_m": [1.8, 2.5]}),
    )
    s, folder = snapshot.load_snapshot(pd.DataFrame([event]))
    assert folder == tmp_path and s.senders.empty  # no messages table
    assert sorted(s.positions["x_m"]) == [-49.0, 1.0, 31.0]
    assert s.positions.set_index("vehicle_id").loc["s", "length_m"] == 5.0  # default size
    top = snapshot.draw(s, "top", tmp_path / "top.png")
    s.positions = None
    s.senders = pd.DataFrame(
        {"sender": ["s"], "distance_m": [50.0], "outcome": ["delivered"], "path": ["dsrc"]}
    )
    ranged = snapshot.draw(s, "range", tmp_path / "range.png")
    assert top.read_bytes().startswith(PNG_MAGIC) and ranged.read_bytes().startswith(PNG_MAGIC)


def test_discover_refuses_folders_without_runs(tmp_path):
    with pytest.raises(ConfigError, match="no such folder"):
        discover(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="not a run folder"):
        discover(tmp_path / "empty")


def test_discover_reads_a_folder_of_run_folders(tmp_path):
    for name, seed, fusion in (("r1", 1, "true"), ("r2", 1, "false")):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "summary.json").write_text(f'{{"scenario": "intersection/setting2", "seed": {seed}}}')
        (folder / "config.resolved.toml").write_text(f"[fusion]\nenabled = {fusion}\n")
    runs = discover(tmp_path)
    assert runs["sharing"].tolist() == [True, False] and runs["setting"].tolist() == [2, 2]
    assert runs["variant"].tolist() == ["intersection/setting2", "intersection/setting2 (no sharing)"]
    assert len(aggregate.baseline_pairs(runs.assign(collisions=[0, 1]))) == 1


def test_document_markdown_and_self_contained_html(tmp_path):
    from analysis.plotting import new_figure, save_figure

    fig = new_figure(2, 2)
    fig.add_subplot().plot([0, 1])
    save_figure(fig, tmp_path / "f.png")
    doc = Document("t")
    doc.heading("S")
    doc.table(["a", "b|c"], [[1, "<x>"]])
    doc.figure(tmp_path / "f.png", "cap")
    doc.missing("Thing", "why")
    paths = doc.write(tmp_path)
    md, page = paths["md"].read_text(), paths["html"].read_text()
    assert "| a | b\\|c |\n|---|---|\n| 1 | <x> |" in md and "![cap](f.png)" in md
    assert "Thing: not available in this run (why)." in md
    assert "&lt;x&gt;" in page and 'src="data:image/png;base64,iVBORw0KGgo' in page and "http" not in page
