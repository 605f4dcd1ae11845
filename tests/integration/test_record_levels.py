"""The record levels on one real run: the online aggregates equal what the full table gives, the sample
is unbiased, and the report and the latency budget work at every level."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from analysis.latency.from_run import budget_from_run
from analysis.report import aggregate, radio_aggregates
from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.net.reception_stats import DISTANCE_BIN_M

SETTINGS = ["simulation.duration_s=60", "roles.connected_share=0.3", "perception.enabled=false"]
Z_999 = 3.29
"""Two-sided 99.9 % normal quantile of the binomial interval below."""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same seed at each level (the level changes what is written, not what is simulated)."""
    folders = {}
    for level in ("all", "sample", "none"):
        config, _ = load_scenario("lane_change/setting1", [*SETTINGS, f"output.receptions='{level}'"])
        folders[level] = tmp_path_factory.mktemp(level) / "run"
        run_one(config, folders[level])
    return folders


def _rx(folder):
    rx = pq.read_table(folder / "messages.parquet", filters=[("event", "=", "rx")]).to_pandas()
    return rx[rx["relay"] == ""]


def _pdr(folder):
    counts = radio_aggregates.read_reception_counts(folder)
    return radio_aggregates.pdr_by_distance(counts, DISTANCE_BIN_M).set_index(
        ["cls", "channel", "distance_m"]
    )


def test_the_aggregated_pdr_by_distance_equals_the_full_tables(runs):
    from_table = aggregate.pdr_by_distance(_rx(runs["all"]), DISTANCE_BIN_M)
    from_table = from_table.set_index(["cls", "channel", "distance_m"])
    for level in ("all", "none"):
        got = _pdr(runs[level]).loc[from_table.index]
        assert (
            got[["candidates", "delivered"]].to_numpy() == from_table[["candidates", "delivered"]].to_numpy()
        ).all()


def test_the_summary_is_the_same_at_every_level(runs):
    def summary(level):
        s = json.loads((runs[level] / "summary.json").read_text())
        return {k: v for k, v in s.items() if k not in ("wall_time_s", "real_time_factor")}

    assert summary("all") == summary("sample") == summary("none")


def test_the_sampled_pdr_is_within_a_binomial_interval_of_the_full_one(runs):
    """Per BSM distance bin with >= 30 sampled candidates: |p_sample - p_all| <= z sqrt(p(1-p)/n_tx)
    with n_tx the sampled transmissions of the bin (receptions of one transmission are correlated, so
    the interval counts transmissions, not receptions: conservative)."""
    full, sample = _rx(runs["all"]), _rx(runs["sample"])
    assert 0.05 < sample["msg_id"].nunique() / full["msg_id"].nunique() < 0.2
    for rx in (full, sample):
        rx["bin"] = np.floor(rx["distance_m"] / DISTANCE_BIN_M)
    bsm = sample[(sample["cls"] == "bsm") & (sample["path"] == "dsrc")]
    checked = 0
    for b, g in bsm.groupby("bin"):
        f = full[(full["cls"] == "bsm") & (full["path"] == "dsrc") & (full["bin"] == b)]
        if len(g) < 30:
            continue
        p_all = (f["outcome"] == "delivered").mean()
        p_sample = (g["outcome"] == "delivered").mean()
        half = Z_999 * np.sqrt(max(p_all * (1 - p_all), 1e-4) / g["msg_id"].nunique())
        assert abs(p_sample - p_all) <= half, (b, p_sample, p_all, half)
        checked += 1
    assert checked >= 1


def test_the_rows_of_a_level(runs):
    n_rx = {level: len(_rx(runs[level])) for level in runs}
    assert n_rx["none"] == 0 and 0 < n_rx["sample"] < n_rx["all"]
    tx = {
        level: pq.read_table(runs[level] / "messages.parquet", filters=[("event", "=", "tx")]).num_rows
        for level in runs
    }
    assert tx["all"] == tx["sample"] == tx["none"]


def test_latency_quantiles_and_budget_at_every_level(runs):
    exact = aggregate.latency_quantiles(_rx(runs["all"])).set_index(["cls", "path", "channel"])
    for level in runs:
        hist = radio_aggregates.latency_quantiles(radio_aggregates.read_latency_histograms(runs[level]))
        hist = hist.set_index(["cls", "path", "channel"]).loc[exact.index]
        assert (hist["count"] == exact["count"]).all()
        assert np.allclose(hist["p50_ms"], exact["p50_ms"], rtol=0.047)
        budget = budget_from_run(runs[level], cls="bsm")
        assert {"dsrc_access", "dsrc_airtime", "dsrc_propagation", "dsrc_host"} <= set(budget.hops)
