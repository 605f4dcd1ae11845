"""Sweeps with real SUMO and a real Dask LocalCluster: ids, common random numbers, skip and redo,
a worker killed mid-run, serial == Dask, and bad sweep files refused before any run."""

import json
import os
import shutil
import signal
import threading
import time
import tomllib
from pathlib import Path

import distributed
import pandas as pd
import pytest

import desim.experiment.run
from desim.errors import ConfigError
from desim.experiment.executors import NOT_IN_TABLE, SweepError, run_sweep
from desim.experiment.sweep import expand, load_sweep, make_sweep, repetition_seed
from tests.conftest import ROOT

SHORT = ["simulation.duration_s=20", "demand.vehicles=10", "demand.depart_window_s=10"]
GRID_KEY = "radio.cch.tx_power_dbm"
SWEEP_TOML = f"""
[sweep]
scenario = "lane_change/setting1"
repetitions = 2
seed = 5
set = {json.dumps(SHORT)}

[grid]
"{GRID_KEY}" = [10, 23]
"""
DEAD_PID = 2**22 + 1  # above Linux's largest pid_max: no such process


def comparable(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=list(NOT_IN_TABLE)).sort_values("run_id").reset_index(drop=True)


def summary_mtimes(out: Path) -> dict[str, int]:
    return {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/summary.json")}


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "short.toml"
    path.write_text(SWEEP_TOML)
    return path


@pytest.fixture(scope="module")
def dask_out(sweep_file, tmp_path_factory) -> tuple[Path, pd.DataFrame]:
    out = tmp_path_factory.mktemp("dask") / "out"
    return out, run_sweep(sweep_file, out, executor="dask", workers=2, progress=True)


@pytest.fixture(scope="module")
def serial_out(sweep_file, tmp_path_factory) -> tuple[Path, pd.DataFrame]:
    out = tmp_path_factory.mktemp("serial") / "out"
    return out, run_sweep(sweep_file, out, executor="serial", progress=False)


def test_dask_sweep_on_a_local_cluster_writes_runs_and_table(sweep_file, dask_out):
    out, table = dask_out
    runs = expand(load_sweep(sweep_file))
    assert len(runs) == len(table) == 4
    assert sorted(table.run_id) == sorted(r.run_id for r in runs) == list(table.run_id)
    assert list(table.columns[:4]) == ["run_id", "repetition", "seed", GRID_KEY]
    assert {"vehicles_total", "bsm_tx", "collisions", "wall_time_s"} <= set(table.columns)
    assert json.loads(table.interaction_sensitivity.iloc[0]) is not None  # a dict key, as JSON text
    assert (table.vehicles_total == 10).all() and (table.ended_by == "duration").all()
    pd.testing.assert_frame_equal(table, pd.read_parquet(out / "runs.parquet"))
    for run in runs:
        summary = json.loads((out / "runs" / run.run_id / "summary.json").read_text())
        row = table.set_index("run_id").loc[run.run_id]
        assert summary["seed"] == row.seed == run.seed and row[GRID_KEY] == run.point[GRID_KEY]
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")]
    again = load_sweep(out / "sweep.resolved.toml")  # the resolved sweep loads and gives the same ids
    assert [r.run_id for r in expand(again)] == [r.run_id for r in runs]


def test_serial_and_dask_give_identical_tables(dask_out, serial_out):
    pd.testing.assert_frame_equal(comparable(dask_out[1]), comparable(serial_out[1]))


def test_common_random_numbers_pair_the_grid_points(sweep_file, dask_out):
    out, table = dask_out
    runs = expand(load_sweep(sweep_file))
    for repetition in (0, 1):
        same = [r for r in runs if r.repetition == repetition]
        assert len({r.seed for r in same}) == 1 and same[0].seed == repetition_seed(5, repetition)
        routes = {(out / "runs" / r.run_id / "routes.rou.xml").read_text() for r in same}
        assert len(routes) == 1, "the same repetition must draw the same traffic at every grid point"
    assert repetition_seed(5, 0) != repetition_seed(5, 1)
    by_point = table.groupby(GRID_KEY).bsm_rx.apply(list)
    assert by_point[10] != by_point[23], "tx power should change receptions of the paired runs"


def test_a_second_run_skips_complete_runs(dask_out, tmp_path, monkeypatch):
    out = tmp_path / "out"
    shutil.copytree(dask_out[0], out)
    before = summary_mtimes(out)

    def no_run(*args, **kwargs):
        raise AssertionError("run_one called for a complete run")

    monkeypatch.setattr(desim.experiment.run, "run_one", no_run)
    monkeypatch.setattr(distributed, "LocalCluster", no_run)  # nothing to do: no cluster either
    for executor in ("serial", "dask"):
        table = run_sweep(out / "sweep.resolved.toml", out, executor=executor, progress=False)
        pd.testing.assert_frame_equal(comparable(table), comparable(dask_out[1]))
    assert summary_mtimes(out) == before


def test_killed_and_incomplete_runs_are_redone(dask_out, tmp_path, monkeypatch):
    out = tmp_path / "out"
    shutil.copytree(dask_out[0], out)
    first, second = sorted(dask_out[1].run_id)[:2]
    (out / "runs" / first / "summary.json").unlink()  # killed before its folder was complete
    hidden = out / "runs" / f".{second}.incomplete-{DEAD_PID}"  # killed mid-run: run_one's temp folder
    (out / "runs" / second).rename(hidden)
    (hidden / "summary.json").unlink()
    calls, real_run_one = [], desim.experiment.run.run_one

    def counting_run_one(config, out_dir, **kwargs):
        calls.append(Path(out_dir).name)
        return real_run_one(config, out_dir, **kwargs)

    monkeypatch.setattr(desim.experiment.run, "run_one", counting_run_one)
    table = run_sweep(out / "sweep.resolved.toml", out, executor="serial", progress=False)
    assert sorted(calls) == sorted([first, second])
    pd.testing.assert_frame_equal(comparable(table), comparable(dask_out[1]))
    assert not hidden.exists() and (out / "runs" / second / "summary.json").is_file()
    assert len(summary_mtimes(out)) == 4


def test_a_worker_killed_mid_run_has_its_run_retried(sweep_file, serial_out, tmp_path):
    out = tmp_path / "out"
    killed: list[str] = []
    stop = threading.Event()

    def kill_first_worker_mid_run() -> None:
        while not stop.is_set() and not killed:
            for tmp in (out / "runs").glob(".*.incomplete-*"):
                pid = int(tmp.name.rsplit("-", 1)[1])
                if pid != os.getpid():
                    os.kill(pid, signal.SIGKILL)
                    killed.append(tmp.name.split(".")[1])
                    break
            time.sleep(0.005)

    watcher = threading.Thread(target=kill_first_worker_mid_run, daemon=True)
    watcher.start()
    try:
        table = run_sweep(sweep_file, out, executor="dask", workers=2, progress=False)
    finally:
        stop.set()
        watcher.join()
    assert killed, "no run was caught in progress"
    assert killed[0] in set(table.run_id) and len(table) == 4
    pd.testing.assert_frame_equal(comparable(table), comparable(serial_out[1]))
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")]


def test_a_failing_run_is_reported_and_the_others_complete(tmp_path):
    sweep = make_sweep(
        {
            "sweep": {"scenario": "lane_change/setting1", "set": SHORT},
            "grid": {"sumo.extra_args": [[], ["--bad"]]},
        }
    )
    with pytest.raises(SweepError, match=r"1 of 2 runs failed .*SumoError") as info:
        run_sweep(sweep, tmp_path / "out", progress=False)
    good, bad = (r.run_id for r in expand(sweep))
    assert list(info.value.failures) == [bad] and list(info.value.table.run_id) == [good]
    assert list(pd.read_parquet(tmp_path / "out/runs.parquet").run_id) == [good]
    assert sorted(p.name for p in (tmp_path / "out/runs").iterdir()) == [good]


def test_grid_values_can_be_inline_tables(tmp_path):
    sweep = make_sweep(
        {
            "sweep": {"scenario": "lane_change/setting1", "set": SHORT},
            "grid": {"radio.cch.pathloss": [{"type": "free_space"}, {"type": "unit_disk", "range_m": 100.0}]},
        }
    )
    table = run_sweep(sweep, tmp_path / "out", progress=False)
    assert sorted(table["radio.cch.pathloss"]) == [
        '{"range_m": 100.0, "type": "unit_disk"}',
        '{"type": "free_space"}',
    ]
    for run in expand(sweep):
        resolved = tomllib.loads((tmp_path / "out/runs" / run.run_id / "config.resolved.toml").read_text())
        assert resolved["radio"]["cch"]["pathloss"] == run.point["radio.cch.pathloss"]


def test_run_ids_do_not_depend_on_grid_order():
    def ids(grid: dict) -> dict:
        sweep = make_sweep({"sweep": {"scenario": "lane_change/setting1", "repetitions": 2}, "grid": grid})
        return {(tuple(sorted(r.point.items())), r.repetition): r.run_id for r in expand(sweep)}

    forward = ids({"roles.av_share": [0.1, 0.5], "schedules.superframe_hz": [1.0, 2.0]})
    backward = ids({"schedules.superframe_hz": [2.0, 1.0], "roles.av_share": [0.5, 0.1]})
    assert forward == backward and len(set(forward.values())) == 8
    subset = ids({"roles.av_share": [0.5]})  # a point keeps its id when other points come and go
    extra = ids({"roles.av_share": [0.5, 0.25, 0.1]})
    assert set(subset.values()) <= set(extra.values())
    traced = make_sweep(
        {"sweep": {"scenario": "lane_change/setting1", "set": ["output.trace=true"]}, "grid": {}}
    )
    plain = make_sweep({"sweep": {"scenario": "lane_change/setting1"}})
    assert expand(traced)[0].run_id == expand(plain)[0].run_id  # output-only settings are not in ids


def test_study_sweeps_load():
    radio = load_sweep(ROOT / "scenarios/studies/sweep_radio_power.toml")
    runs = expand(radio)
    assert len(runs) == radio.size == 4 * 3 * 2 * 3  # models x powers x BSM rates x repetitions
    assert {r.config.radio.cch.pathloss.type for r in runs} >= {"free_space", "two_ray_interference"}
    assert {r.config.schedules.bsm_hz for r in runs} == {5.0, 10.0}
    assert {r.config.simulation.duration_s for r in runs} == {120.0}
    rate = load_sweep(ROOT / "scenarios/studies/sweep_superframe_rate.toml")
    assert {(r.config.schedules.superframe_hz, r.config.roles.av_share) for r in expand(rate)} == {
        (hz, av) for hz in (0.5, 1.0, 2.0, 5.0) for av in (0.1, 0.25, 0.5)
    }


BAD = {
    "unknown sweep key": ("[sweep]\nscenario='lane_change/setting1'\nrepetition=3\n", "sweep.repetition"),
    "unknown table": ("[sweep]\nscenario='lane_change/setting1'\n[grids]\n", "grids: unknown key"),
    "grid key not in config": (
        "[sweep]\nscenario='lane_change/setting1'\n[grid]\n'radio.cch.tx_powr_dbm'=[1, 2]\n",
        "radio.cch.tx_powr_dbm: unknown key",
    ),
    "bad grid value": (
        "[sweep]\nscenario='lane_change/setting1'\n[grid]\n'radio.cch.tx_power_dbm'=[20, 99]\n",
        r"grid point \{radio.cch.tx_power_dbm=99\}.*less than or equal to 33",
    ),
    "bad model": (
        "[sweep]\nscenario='lane_change/setting1'\n[grid]\n'radio.cch.pathloss'=[{type='nope'}]\n",
        "radio.cch.pathloss.*unknown radio model 'nope'",
    ),
    "not a list": (
        "[sweep]\nscenario='lane_change/setting1'\n[grid]\n'roles.av_share'=0.5\n",
        "grid.roles.av_share: Input should be a valid list",
    ),
    "seed in grid": (
        "[sweep]\nscenario='lane_change/setting1'\n[grid]\n'simulation.seed'=[1, 2]\n",
        "grid.simulation.seed: simulation.seed is chosen by the sweep",
    ),
    "repetitions": ("[sweep]\nscenario='lane_change/setting1'\nrepetitions=0\n", "sweep.repetitions"),
    "scenario": ("[sweep]\nscenario='no/such'\n", "sweep.scenario: 'no/such' is neither a file"),
    "syntax": ("[sweep\n", "TOML syntax error"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_sweep_files_fail_before_any_run(case, tmp_path):
    text, message = BAD[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message) as info:
        run_sweep(path, tmp_path / "out", executor="dask", workers=2, progress=False)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "out").exists()
