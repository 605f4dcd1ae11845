"""desim.run from a config object, desim.load, desim.sweep from Python (real SUMO, short runs)."""

import pytest

import desim
from desim.config import load_scenario

SHORT = {"demand.vehicles": 6, "demand.depart_window_s": 4}


def test_run_takes_a_config_object_with_overrides_and_load_reads_the_folder_back(tmp_path):
    config, _ = load_scenario("lane_change/setting1")
    run = desim.run(config, seed=5, duration_s=8, set=SHORT, out=tmp_path / "run")
    assert run.summary["seed"] == 5 and run.summary["sim_time_s"] == pytest.approx(8.0)
    assert run.config.demand.vehicles == 6 and "messages" in run.tables
    again = desim.load(tmp_path / "run")
    assert again.summary == run.summary and len(again.table("vehicles")) == run.summary["vehicles_total"]
    with pytest.raises(desim.ConfigError, match="no table 'nope'"):
        run.table("nope")
    with pytest.raises(desim.ConfigError, match="roles.av_share"):
        desim.run(config, set={"roles.av_share": 2.0}, out=tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


def test_sweep_returns_the_runs_table(tmp_path):
    table = desim.sweep(
        "lane_change/setting1",
        grid={"schedules.bsm_hz": [10, 5]},
        set={**SHORT, "simulation.duration_s": 5},
        out=tmp_path / "sweep",
    )
    assert len(table) == 2 and sorted(table["schedules.bsm_hz"]) == [5, 10]
    assert (tmp_path / "sweep" / "runs.parquet").is_file()
