"""Find the runs under a report folder: a run folder, a sweep folder, or a folder of either.

    run folder     summary.json (+ config.resolved.toml, the Parquet tables)
    sweep folder   runs.parquet, sweep.resolved.toml, runs/<run_id>/ (desim.experiment.executors)
    collection     sub-folders that are run or sweep folders (e.g. runs/thesis/<experiment>_setting<N>/)

One row per run: folder, source (sweep name), run_id, scenario, experiment, setting, repetition, seed,
sharing (fusion.enabled), point (grid values other than fusion.enabled), point_label, variant, and
every summary key.

Which files may be absent: summary.json makes a run folder and runs.parquet a sweep folder; a sweep's
run without summary.json takes its row of runs.parquet; without config.resolved.toml fusion.enabled
takes desim.config's default; without sweep.resolved.toml the grid keys are runs.parquet's columns
between `seed` and the first summary key. A file that is present is read in full and must be valid
(analysis.run_files): a summary is a JSON object with at least SUMMARY_KEYS.
"""

import json
import math
import re
from pathlib import Path

import pandas as pd

from analysis.run_files import (
    SUMMARY_FILE,
    config_value,
    read_json_object,
    read_run_config,
    read_table,
    read_toml_table,
)
from desim.errors import ConfigError

SHARING_KEY = "fusion.enabled"
SETTING_NAME = re.compile(r"^(?P<experiment>.+)/setting(?P<setting>\d+)$")
SUMMARY_KEYS = ("scenario", "seed")
"""What the report cannot group or pair runs without (desim.experiment.run writes both into every summary)."""


def is_run(folder: Path) -> bool:
    return (folder / SUMMARY_FILE).is_file()


def is_sweep(folder: Path) -> bool:
    return (folder / "runs.parquet").is_file()


def discover(folder: str | Path) -> pd.DataFrame:
    """All runs under `folder` (ConfigError if it holds none); sorted by source, scenario, repetition."""
    folder = Path(folder)
    if not folder.exists():
        raise ConfigError(f"report: no such folder: {folder}")
    if not folder.is_dir():
        raise ConfigError(f"report: not a folder: {folder} (give a run folder or a sweep folder)")
    if is_run(folder):
        rows = [_run_row(folder, source="")]
    elif is_sweep(folder):
        rows = _sweep_rows(folder)
    else:
        rows = []
        for sub in sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")):
            if is_sweep(sub):
                rows += _sweep_rows(sub)
            elif is_run(sub):
                rows.append(_run_row(sub, source=""))
    if not rows:
        raise ConfigError(
            f"report: {folder} is not a run folder (summary.json), a sweep folder (runs.parquet) "
            "or a folder of them"
        )
    runs = pd.DataFrame(rows)
    runs["repetition"] = runs["repetition"].astype("Int64")
    return runs.sort_values(
        ["source", "scenario", "point_label", "repetition", "seed", "sharing"],
        ascending=[True, True, True, True, True, False],
        na_position="first",
        ignore_index=True,
    )


def _sweep_rows(folder: Path) -> list[dict]:
    table = read_table(folder, "runs", ["run_id"], all_columns=True)
    keys = _grid_keys(folder, table)
    rows = []
    for record in table.to_dict("records"):
        point = {k: _plain(record.get(k)) for k in keys}
        run_folder = folder / "runs" / str(record["run_id"])
        summary = _read_summary(run_folder)
        if summary is None:
            fallback = {k: _plain(v) for k, v in record.items() if k not in keys}
            summary = _checked_summary(fallback, folder / "runs.parquet")
        rows.append(
            _row(run_folder, folder.name, summary, point, record.get("repetition"), str(record["run_id"]))
        )
    return rows


def _run_row(folder: Path, source: str) -> dict:
    return _row(folder, source, _read_summary(folder), {}, None, folder.name)


def _row(folder: Path, source: str, summary: dict, point: dict, repetition, run_id: str) -> dict:
    scenario = str(summary.get("scenario", ""))
    match = SETTING_NAME.match(scenario)
    sharing = point.pop(SHARING_KEY, None)
    if sharing is None:
        sharing = _config_sharing(folder)
    label = ", ".join(f"{k}={_show(v)}" for k, v in sorted(point.items()))
    return {
        **summary,
        "folder": str(folder),
        "source": source,
        "run_id": run_id,
        "scenario": scenario,
        "experiment": match["experiment"] if match else scenario,
        "setting": int(match["setting"]) if match else None,
        "repetition": None if repetition is None or pd.isna(repetition) else int(repetition),
        "seed": summary.get("seed"),
        "sharing": bool(sharing),
        "point": point,
        "point_label": label,
        "variant": scenario + (f" [{label}]" if label else "") + ("" if sharing else " (no sharing)"),
    }


def _grid_keys(folder: Path, table: pd.DataFrame) -> list[str]:
    """Grid keys from sweep.resolved.toml, else the columns between `seed` and the summary's first key."""
    path = folder / "sweep.resolved.toml"
    sweep = read_toml_table(path)
    if sweep is not None:
        grid = sweep.get("grid", {})
        if not isinstance(grid, dict):
            raise ConfigError(f"{path}: grid: expected a table of keys and values, got {grid!r}")
        return list(grid)
    columns = list(table.columns)
    start = columns.index("seed") + 1 if "seed" in columns else 0
    end = columns.index("scenario") if "scenario" in columns else start
    return columns[start:end]


def _read_summary(folder: Path) -> dict | None:
    """The run's summary.json, checked (None if the run has none)."""
    path = folder / SUMMARY_FILE
    summary = read_json_object(path)
    return None if summary is None else _checked_summary(summary, path)


def _checked_summary(summary: dict, path: Path) -> dict:
    """SUMMARY_KEYS present; interaction_sensitivity (JSON text in runs.parquet) as a dict of AVs -> share."""
    missing = [k for k in SUMMARY_KEYS if k not in summary]
    if missing:
        raise ConfigError(f"{path}: no {', '.join(missing)} (a run's summary has {', '.join(SUMMARY_KEYS)})")
    sensitivity = summary.get("interaction_sensitivity")
    if isinstance(sensitivity, str):
        try:
            sensitivity = json.loads(sensitivity)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"{path}: interaction_sensitivity: invalid JSON ({exc})") from None
        summary = {**summary, "interaction_sensitivity": sensitivity}
    if not (sensitivity is None or isinstance(sensitivity, dict) or _is_nan(sensitivity)):
        raise ConfigError(
            f"{path}: interaction_sensitivity: expected an object of AVs -> share, got {sensitivity!r}"
        )
    return summary


def _is_nan(value) -> bool:
    return isinstance(value, float) and math.isnan(value)


def _config_sharing(folder: Path) -> bool:
    """fusion.enabled of the run's config.resolved.toml (desim.config's default without one)."""
    config, path = read_run_config(folder)
    return bool(config_value(config, SHARING_KEY, path))


def _plain(value):
    """numpy scalars -> Python; JSON text of dict/list grid values -> the value."""
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, str) and value[:1] in "{[":
        try:
            return json.loads(value)
        except json.JSONDecodeError:
            return value
    return value


def _show(value) -> str:
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}={_show(v)}" for k, v in value.items()) + "}"
    return json.dumps(value) if isinstance(value, bool) else str(value)
