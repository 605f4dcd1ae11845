"""Loud reads of run and sweep folders: absent files give None or defaults, unreadable ones a one-line
ConfigError naming the file; config values come from the run's config with desim.config's defaults."""

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from analysis.report import snapshot
from analysis.report.discover import discover
from analysis.run_files import config_value, read_json_object, read_run_config, read_table
from desim.config import FusionSection, PerceptionSection
from desim.errors import ConfigError


def write_parquet(folder, name, frame: pd.DataFrame):
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), folder / f"{name}.parquet")


def one_line_error(call, *names: str) -> str:
    """The ConfigError `call()` raises: one line, naming each of `names`."""
    with pytest.raises(ConfigError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message
    for name in names:
        assert name in message
    return message


MESSAGES = pd.DataFrame({"event": ["tx", "rx", "rx"], "msg_id": [1, 1, 2], "outcome": ["", "ok", "lost"]})


def test_read_table_reads_the_columns_asked_for_and_filters(tmp_path):
    write_parquet(tmp_path, "messages", MESSAGES)
    rx = read_table(tmp_path, "messages", ["msg_id", "outcome"], filters=[("event", "=", "rx")])
    assert list(rx.columns) == ["msg_id", "outcome"] and rx["msg_id"].tolist() == [1, 2]
    every = read_table(tmp_path, "messages", ["msg_id"], all_columns=True)
    assert list(every.columns) == ["event", "msg_id", "outcome"]


def test_an_absent_table_is_none(tmp_path):
    assert read_table(tmp_path, "messages", ["msg_id"]) is None


@pytest.mark.parametrize("content", [b"", b"PAR1", b"not parquet at all", b"PAR1" + b"\x00" * 64 + b"PAR1"])
def test_a_corrupt_table_names_the_file(tmp_path, content):
    (tmp_path / "messages.parquet").write_bytes(content)
    message = one_line_error(lambda: read_table(tmp_path, "messages", ["msg_id"]), "messages.parquet")
    assert "not a readable Parquet table" in message


def test_a_truncated_table_names_the_file(tmp_path):
    write_parquet(tmp_path, "messages", MESSAGES)
    data = (tmp_path / "messages.parquet").read_bytes()
    (tmp_path / "messages.parquet").write_bytes(data[: len(data) // 2])
    one_line_error(lambda: read_table(tmp_path, "messages", ["msg_id"]), str(tmp_path / "messages.parquet"))


def test_a_missing_column_or_filter_column_names_the_file_and_the_column(tmp_path):
    write_parquet(tmp_path, "messages", MESSAGES.drop(columns="outcome"))
    message = one_line_error(
        lambda: read_table(tmp_path, "messages", ["msg_id", "outcome"]), "messages.parquet", "outcome"
    )
    assert message.endswith("(has: event, msg_id)")
    write_parquet(tmp_path, "messages", MESSAGES.drop(columns="event"))
    one_line_error(
        lambda: read_table(tmp_path, "messages", ["msg_id"], filters=[("event", "=", "rx")]),
        "messages.parquet",
        "missing columns event",
    )


def test_json_objects(tmp_path):
    path = tmp_path / "summary.json"
    assert read_json_object(path) is None
    path.write_text('{"seed": 3}')
    assert read_json_object(path) == {"seed": 3}
    path.write_text('{"seed": 3')
    assert "invalid JSON" in one_line_error(lambda: read_json_object(path), str(path))
    path.write_text("[1, 2]")
    assert "expected a JSON object" in one_line_error(lambda: read_json_object(path), str(path))
    path.write_bytes(b"\xff\xfe{")
    assert "cannot read" in one_line_error(lambda: read_json_object(path), str(path))


def test_config_values_default_to_desim_config(tmp_path):
    config, path = read_run_config(tmp_path)  # no config.resolved.toml
    assert config == {} and path == tmp_path / "config.resolved.toml"
    assert config_value(config, "fusion.window_s", path) == FusionSection.model_fields["window_s"].default
    range_m = PerceptionSection.model_fields["max_range_m"].default
    assert config_value({"perception": {}}, "perception.max_range_m", path) == range_m
    assert config_value({"fusion": {"window_s": 0.7}}, "fusion.window_s", path) == 0.7
    assert config_value({"fusion": {"enabled": False}}, "fusion.enabled", path) is False


@pytest.mark.parametrize(
    ("config", "expected"),
    [
        ({"fusion": {"window_s": "long"}}, "fusion.window_s: Input should be a valid number"),
        ({"fusion": {"window_s": -1.0}}, "fusion.window_s: Input should be greater than 0 (got -1.0)"),
        ({"fusion": 3}, "fusion: expected a table, got 3"),
    ],
)
def test_bad_config_values_name_the_file_and_key(tmp_path, config, expected):
    path = tmp_path / "config.resolved.toml"
    message = one_line_error(lambda: config_value(config, "fusion.window_s", path), str(path))
    assert message.startswith(f"{path}: {expected}")


def test_a_broken_config_file_names_the_file(tmp_path):
    (tmp_path / "config.resolved.toml").write_text("[fusion\nwindow_s = 1\n")
    one_line_error(lambda: read_run_config(tmp_path), "config.resolved.toml", "TOML syntax error")


def test_an_unknown_config_key_is_a_programming_error():
    with pytest.raises(KeyError):
        config_value({}, "fusion.no_such_key", None)


def snapshot_run(folder, config_text: str | None) -> tuple[snapshot.Snapshot, object]:
    """A run folder with one FN event at t = 10 s and superframes from s1 (t 9.6 s) and s2 (t 8.0 s)."""
    if config_text is not None:
        (folder / "config.resolved.toml").write_text(config_text)
    rx = {
        "cls": "superframe",
        "path": "dsrc",
        "channel": 172,
        "receiver": "a",
        "t_arrival_s": 10.0,
        "outcome": "delivered",
        "latency_s": 0.001,
        "relay": "",
        "event": "rx",
    }
    write_parquet(
        folder,
        "messages",
        pd.DataFrame(
            [
                {**rx, "sender": "s1", "t_start_s": 9.6, "distance_m": 40.0},
                {**rx, "sender": "s2", "t_start_s": 8.0, "distance_m": 90.0},
            ]
        ),
    )
    event = {"t_s": 10.0, "av": "a", "verdict": "passed", "interaction_size": 1, "folder": str(folder)}
    return snapshot.load_snapshot(pd.DataFrame([event]))


def test_snapshot_takes_range_and_window_from_the_run_config(tmp_path):
    s, _ = snapshot_run(tmp_path, "[fusion]\nwindow_s = 3.0\n\n[perception]\nmax_range_m = 80.0\n")
    assert s.range_m == 80.0 and s.shared_range_m == 160.0
    assert s.senders["sender"].tolist() == ["s1", "s2"]  # s2 (2 s before) is inside a 3 s window


def test_snapshot_defaults_come_from_desim_config(tmp_path):
    s, _ = snapshot_run(tmp_path, None)
    assert s.range_m == PerceptionSection.model_fields["max_range_m"].default
    assert s.senders["sender"].tolist() == ["s1"]  # FusionSection's 1.5 s window leaves s2 out


def test_snapshot_with_a_broken_config_names_the_file(tmp_path):
    one_line_error(
        lambda: snapshot_run(tmp_path, "[perception]\nmax_range_m = 0\n"),
        "config.resolved.toml",
        "perception.max_range_m",
    )


def make_run(folder, summary: str, config: str | None = None):
    folder.mkdir()
    (folder / "summary.json").write_text(summary)
    if config is not None:
        (folder / "config.resolved.toml").write_text(config)
    return folder


@pytest.mark.parametrize(
    ("summary", "config", "expected"),
    [
        ('{"scenario": "x"', None, "summary.json: invalid JSON"),
        ('["scenario", "seed"]', None, "summary.json: expected a JSON object"),
        ('{"scenario": "x"}', None, "summary.json: no seed"),
        ('{"scenario": "x", "seed": 1, "interaction_sensitivity": "{1:"}', None, "interaction_sensitivity"),
        ('{"scenario": "x", "seed": 1, "interaction_sensitivity": [0.5]}', None, "interaction_sensitivity"),
        ('{"scenario": "x", "seed": 1}', "[fusion]\nenabled = 'maybe'\n", "fusion.enabled"),
        ('{"scenario": "x", "seed": 1}', "fusion = [", "config.resolved.toml: TOML syntax error"),
    ],
)
def test_discover_names_the_unreadable_file_of_a_run(tmp_path, summary, config, expected):
    run = make_run(tmp_path / "r1", summary, config)
    message = one_line_error(lambda: discover(run), str(run), expected)
    assert message.startswith(str(run))


def sweep_folder(tmp_path, runs: pd.DataFrame, sweep_toml: str | None = None):
    folder = tmp_path / "sweep"
    folder.mkdir()
    write_parquet(folder, "runs", runs)
    if sweep_toml is not None:
        (folder / "sweep.resolved.toml").write_text(sweep_toml)
    return folder


RUNS = pd.DataFrame(
    {"run_id": ["a", "b"], "repetition": [0, 0], "seed": [1, 1], "fusion.enabled": [True, False]}
).assign(scenario="lane_change/setting1", sim_time_s=30.0)


def test_a_sweep_without_run_folders_takes_the_runs_table(tmp_path):
    runs = discover(sweep_folder(tmp_path, RUNS, '[grid]\n"fusion.enabled" = [true, false]\n'))
    assert runs["sharing"].tolist() == [True, False] and runs["sim_time_s"].tolist() == [30.0, 30.0]


@pytest.mark.parametrize(
    ("runs", "sweep_toml", "expected"),
    [
        (RUNS.drop(columns="run_id"), None, "runs.parquet: missing columns run_id"),
        (RUNS.drop(columns="seed"), '[grid]\n"fusion.enabled" = [true]\n', "runs.parquet: no seed"),
        (RUNS, "[grid\n", "sweep.resolved.toml: TOML syntax error"),
        (RUNS, "grid = 3\n", "sweep.resolved.toml: grid: expected a table"),
    ],
)
def test_discover_names_the_unreadable_file_of_a_sweep(tmp_path, runs, sweep_toml, expected):
    folder = sweep_folder(tmp_path, runs, sweep_toml)
    one_line_error(lambda: discover(folder), str(folder), expected)


def test_a_corrupt_runs_table_names_it(tmp_path):
    folder = tmp_path / "sweep"
    folder.mkdir()
    (folder / "runs.parquet").write_text("run_id,seed\n")
    one_line_error(lambda: discover(folder), str(folder / "runs.parquet"), "not a readable Parquet table")
