"""Latency budgets: Table 5 preset, hand-computed sums and shares, analytic medians, run folders, errors."""

import csv
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from analysis.latency import (
    analyse,
    budget_from_run,
    budget_from_toml,
    format_latency_table,
    load_budget,
    make_budget,
    write_latency_report,
)
from desim.errors import ConfigError

STUDY = Path(__file__).resolve().parents[3] / "scenarios" / "studies" / "latency_thesis.toml"
TABLE5_MAX_MS = {  # thesis Table 5: maxima over 5,000 interactions
    "dsrc_rsu_obu": 100.0,
    "obu_host": 10.0,
    "host_cloud": 300.0,
    "cloud_cloud": 100.0,
    "cloud_host": 250.0,
}


def write(tmp_path: Path, text: str, name: str = "budget.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def by(rows: list[dict], key: str) -> dict[str, dict]:
    return {r[key]: r for r in rows}


CONSTANT_BUDGET = """
[budget]
preset = "none"
deadline_s = 0.1
interactions = 200
source = "a"
sink = "d"

[[hop]]
name = "ab"
from = "a"
to = "b"
latency = { type = "constant", latency_s = 0.03 }

[[hop]]
name = "bd"
from = "b"
to = "d"
latency = { type = "constant", latency_s = 0.02 }

[[hop]]
name = "ac"
from = "a"
to = "c"
latency = { type = "constant", latency_s = 0.07 }

[[hop]]
name = "cd"
from = "c"
to = "d"
latency = { type = "constant", latency_s = 0.05 }
"""


def test_thesis_preset_maxima_match_table5():
    result = analyse(budget_from_toml(STUDY))
    assert result["interactions"] == 5000
    assert result["deadline_s"] == 0.1
    hops = by(result["hops"], "hop")
    for hop, max_ms in TABLE5_MAX_MS.items():
        assert hops[hop]["max_ms"] == pytest.approx(max_ms, rel=0.10), hop
        assert hops[hop]["p50_ms"] < hops[hop]["p95_ms"] < hops[hop]["p99_ms"] < hops[hop]["max_ms"]
    paths = by(result["paths"], "path")
    assert set(paths) == {"v2v_dsrc", "one_cloud", "two_clouds"}
    # Each reconstructed hop has a floor of 20 % of its maximum: a cloud path's floor is at least
    # 0.2 * (100 + 10 + 300 + 250) ms = 132 ms > 100 ms, so it always misses the safety deadline.
    assert paths["one_cloud"]["share_over_deadline"] == 1.0
    assert paths["two_clouds"]["share_over_deadline"] == 1.0
    assert paths["two_clouds"]["dominant_hop"] == "host_cloud"
    assert paths["v2v_dsrc"]["share_over_deadline"] < 1.0


def test_preset_without_paths_finds_every_simple_path(tmp_path):
    budget = budget_from_toml(write(tmp_path, "[budget]\ninteractions = 100\n"))
    assert set(budget.paths.values()) == {
        ("rsu", "obu", "obu_remote", "host_remote"),
        ("rsu", "obu", "host", "cloud_a", "host_remote"),
        ("rsu", "obu", "host", "cloud_a", "cloud_b", "host_remote"),
    }


def test_constant_hops_give_exact_sums_and_shares(tmp_path):
    result = analyse(budget_from_toml(write(tmp_path, CONSTANT_BUDGET)))
    paths = {tuple(r["nodes"]): r for r in result["paths"]}
    short, long_ = paths[("a", "b", "d")], paths[("a", "c", "d")]
    for key in ("p50_ms", "p95_ms", "p99_ms", "max_ms", "mean_ms"):
        assert short[key] == pytest.approx(50.0, abs=1e-9)
        assert long_[key] == pytest.approx(120.0, abs=1e-9)
    assert short["share_over_deadline"] == 0.0
    assert long_["share_over_deadline"] == 1.0
    assert short["dominant_hop"] == "ab"
    assert long_["dominant_hop"] == "ac"
    assert long_["dominant_share"] == pytest.approx(70.0 / 120.0)
    assert np.all(result["path_totals_s"][long_["path"]] == pytest.approx(0.12))


def test_sum_of_two_uniforms_has_the_analytic_median(tmp_path):
    # U(0, 0.1) + U(0, 0.1) is triangular on [0, 0.2]: median 0.1 s, P(sum > 0.15) = 0.5 * 0.5^2 = 0.125.
    # Standard error of the sample median: 0.5 / sqrt(N) / f(0.1) = 0.5 / 141.4 / 10 = 0.35 ms.
    text = """
[budget]
preset = "none"
interactions = 20000
deadline_s = 0.15
seed = 7

[[hop]]
name = "first"
from = "x"
to = "y"
latency = { type = "uniform", low_s = 0.0, high_s = 0.1 }

[[hop]]
name = "second"
from = "y"
to = "z"
latency = { type = "uniform", low_s = 0.0, high_s = 0.1 }

[[path]]
name = "xz"
nodes = ["x", "y", "z"]
"""
    result = analyse(budget_from_toml(write(tmp_path, text)))
    (row,) = result["paths"]
    assert row["p50_ms"] == pytest.approx(100.0, abs=2.0)
    assert row["mean_ms"] == pytest.approx(100.0, abs=1.0)
    assert row["share_over_deadline"] == pytest.approx(0.125, abs=0.01)  # SE 0.0023
    assert row["max_ms"] <= 200.0


def test_same_seed_same_numbers_and_override_keeps_endpoints(tmp_path):
    text = """
[budget]
interactions = 500

[[hop]]
name = "host_cloud"
latency = { type = "constant", latency_s = 1.0 }
"""
    path = write(tmp_path, text)
    first, second = analyse(budget_from_toml(path)), analyse(budget_from_toml(path))
    assert first["paths"] == second["paths"]
    hops = by(first["hops"], "hop")
    assert (hops["host_cloud"]["from"], hops["host_cloud"]["to"]) == ("host", "cloud_a")
    assert hops["host_cloud"]["max_ms"] == pytest.approx(1000.0)
    paths = by(first["paths"], "path")
    assert paths["rsu>obu>host>cloud_a>host_remote"]["dominant_hop"] == "host_cloud"


def test_dominant_hop_is_the_largest_mean_contribution(tmp_path):
    # Means: spiky 0.5 * 0.2 = 0.1 s (max 0.2 s); steady 0.11 s: steady dominates although spiky has the max.
    text = """
[budget]
preset = "none"
interactions = 4000

[[hop]]
name = "spiky"
from = "a"
to = "b"
latency = { type = "empirical", samples_s = [0.0, 0.2] }

[[hop]]
name = "steady"
from = "b"
to = "c"
latency = { type = "constant", latency_s = 0.11 }

[[path]]
name = "abc"
nodes = ["a", "b", "c"]
"""
    result = analyse(budget_from_toml(write(tmp_path, text)))
    (row,) = result["paths"]
    assert row["dominant_hop"] == "steady"
    assert by(result["hops"], "hop")["spiky"]["max_ms"] == pytest.approx(200.0)


def latency_table(rows: list[tuple]) -> pa.Table:
    msg_id, path, receiver, hop, latency_s = zip(*rows, strict=True)
    return pa.table(
        {
            "msg_id": pa.array(msg_id, pa.int64()),
            "path": pa.array(path, pa.string()),
            "receiver": pa.array(receiver, pa.string()),
            "hop": pa.array(hop, pa.string()),
            "latency_s": pa.array(latency_s, pa.float64()),
        }
    )


def test_budget_from_run_reproduces_recorded_totals(tmp_path):
    rows = [
        # DSRC msg 1: shared access 2 ms + airtime 0.5 ms, then per receiver propagation + host.
        (1, "dsrc", "", "access", 0.002),
        (1, "dsrc", "", "airtime", 0.0005),
        (1, "dsrc", "v1", "propagation", 1e-6),
        (1, "dsrc", "v1", "host", 0.004),
        (1, "dsrc", "v2", "propagation", 2e-6),
        (1, "dsrc", "v2", "host", 0.006),
        # DSRC msg 2 delivered to nobody: its shared hops are samples but not an interaction.
        (2, "dsrc", "", "access", 0.003),
        (2, "dsrc", "", "airtime", 0.0005),
        # Cellular msg 3 to two receivers (cloud_to_cloud recorded as 0: one cloud).
        (3, "cellular", "v1", "uplink", 0.150),
        (3, "cellular", "v1", "cloud", 0.010),
        (3, "cellular", "v1", "cloud_to_cloud", 0.0),
        (3, "cellular", "v1", "downlink", 0.100),
        (3, "cellular", "v1", "host", 0.005),
        (3, "cellular", "v2", "uplink", 0.150),
        (3, "cellular", "v2", "cloud", 0.010),
        (3, "cellular", "v2", "cloud_to_cloud", 0.0),
        (3, "cellular", "v2", "downlink", 0.120),
        (3, "cellular", "v2", "host", 0.007),
    ]
    pq.write_table(latency_table(rows), tmp_path / "latency.parquet")
    budget = budget_from_run(tmp_path, interactions=300)
    assert budget.paths["dsrc"] == ("obu_tx", "dsrc_tx_start", "dsrc_tx_end", "dsrc_obu_rx", "rx")
    assert len(budget.paths["cellular"]) == 6
    assert sorted(budget.recorded_totals_s["dsrc"]) == pytest.approx([0.006501, 0.008502])
    assert sorted(budget.recorded_totals_s["cellular"]) == pytest.approx([0.265, 0.287])
    assert sorted(budget.hops["dsrc_access"].latency.params["samples_s"]) == [0.002, 0.003]
    result = analyse(budget)
    paths = by(result["paths"], "path")
    assert paths["cellular"]["recorded_n"] == 2
    assert paths["cellular"]["recorded_max_ms"] == pytest.approx(287.0)
    assert paths["cellular"]["recorded_share_over_deadline"] == 1.0
    assert paths["dsrc"]["recorded_share_over_deadline"] == 0.0
    assert paths["cellular"]["dominant_hop"] == "cellular_uplink"
    # Independent draws of the empirical hops stay within the recorded ranges of each hop.
    assert 0.265 - 1e-12 <= paths["cellular"]["p50_ms"] / 1e3 <= 0.287 + 1e-12
    assert load_budget(tmp_path).paths == budget.paths


def test_budget_from_run_with_constant_hops_reproduces_totals_exactly(tmp_path):
    rows = [
        (i, "cellular", "v1", hop, s) for i in range(3) for hop, s in (("uplink", 0.2), ("downlink", 0.1))
    ]
    pq.write_table(latency_table(rows), tmp_path / "latency.parquet")
    budget = budget_from_run(tmp_path, interactions=100)
    assert budget.paths == {"cellular": ("obu_tx", "cloud_a", "rx")}  # missing hops skipped
    result = analyse(budget)
    (row,) = result["paths"]
    assert row["p50_ms"] == pytest.approx(300.0) and row["max_ms"] == pytest.approx(300.0)
    assert row["recorded_p50_ms"] == pytest.approx(300.0)
    assert budget.recorded_totals_s["cellular"] == pytest.approx([0.3, 0.3, 0.3])


def test_budget_from_run_without_latency_table_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="latency.parquet"):
        budget_from_run(tmp_path)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[budget]\ninteraction = 10\n", r"budget\.interaction: unknown key; allowed here: interactions"),
        ("[budget]\npreset = 'thesis'\n", r"budget\.preset: "),
        (
            "[[hop]]\nname = 'h'\nfrom = 'a'\nto = 'b'\nlatency = { type = 'nosuch' }\n",
            r"hop\[0\]\.latency: unknown latency model 'nosuch'; allowed: .*constant",
        ),
        (
            "[[hop]]\nname = 'h'\nfrom = 'a'\nto = 'b'\nlatency = { type = 'nakagami' }\n",
            r"hop\[0\]\.latency: unknown latency model 'nakagami'",
        ),
        (
            "[[hop]]\nname = 'h'\nfrom = 'a'\nto = 'b'\nlatency = { type = 'constant', latency = 1 }\n",
            r"hop\[0\]\.latency: constant: unknown parameter 'latency'",
        ),
        (
            "[[hop]]\nname = 'h'\nfrom = 'a'\nto = 'b'\nlatency = { type = 'constant' }\ncolour = 1\n",
            r"hop\[0\]\.colour",
        ),
        (
            "[[path]]\nname = 'p'\nnodes = ['rsu', 'obu', 'mars']\n",
            r"path\[0\]\.nodes: unknown node 'mars'; nodes: rsu, obu",
        ),
        ("[[path]]\nname = 'p'\nnodes = ['rsu', 'host']\n", r"path\[0\]\.nodes: no hop rsu -> host"),
        (
            "[[hop]]\nname = 'new'\nlatency = { type = 'constant' }\n",
            r"hop\[0\]\.from: required for a new hop",
        ),
        ("[budget]\npreset = 'none'\nsource = 'a'\n", r"budget\.source: unknown node 'a'"),
        ("[budget\n", r"TOML syntax error"),
    ],
)
def test_bad_budget_is_a_one_line_config_error(tmp_path, text, expected):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=expected) as info:
        budget_from_toml(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))


def test_report_writes_tables_and_figures(tmp_path):
    result = analyse(budget_from_toml(write(tmp_path, CONSTANT_BUDGET)))
    files = write_latency_report(result, tmp_path / "out")
    assert set(files) == {"hops.csv", "paths.csv", "latency_cdf.png", "latency_stack.png"}
    for name in ("latency_cdf.png", "latency_stack.png"):
        assert files[name].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with files["hops.csv"].open() as f:
        hops = list(csv.DictReader(f))
    assert [h["hop"] for h in hops] == ["ab", "bd", "ac", "cd"]
    assert float(hops[0]["max_ms"]) == pytest.approx(30.0)
    with files["paths.csv"].open() as f:
        paths = {p["nodes"]: p for p in csv.DictReader(f)}
    assert float(paths["a>c>d"]["share_over_deadline"]) == 1.0
    assert paths["a>c>d"]["dominant_hop"] == "ac"


def test_printed_tables_list_every_hop_and_path(tmp_path):
    result = analyse(budget_from_toml(write(tmp_path, CONSTANT_BUDGET)))
    lines = format_latency_table(result).splitlines()
    assert lines[0].split()[:3] == ["hop", "p50", "ms"]
    assert [line.split()[0] for line in lines[1:5]] == ["ab", "bd", "ac", "cd"]
    assert lines[6].startswith("path") and ">100ms" in lines[6]
    assert lines[7].split()[0] == "a>b>d" and lines[7].split()[-1] == "ab"


def test_make_budget_takes_sampling_options_by_keyword_only():
    hops = budget_from_toml(STUDY).hops.values()
    with pytest.raises(TypeError):
        make_budget(list(hops), None, "rsu", "host_remote", 100)
    budget = make_budget(list(hops), None, "rsu", "host_remote", interactions=100, seed=4)
    assert (budget.interactions, budget.seed) == (100, 4) and len(budget.paths) == 3
