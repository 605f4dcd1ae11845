"""The files of run and sweep folders, read loudly: a file that is present but unreadable (corrupt Parquet,
invalid JSON or TOML, a value of the wrong type, a table without a column the reader needs) is a
one-line ConfigError that names the file and what is wrong, never a silently missing report section.

A file that is absent gives None (or, for config.resolved.toml, desim.config's defaults): whether its
absence is allowed is the caller's to say, and each caller says which of its files are optional
(analysis.report.readers, analysis.report.discover, analysis.latency.from_run).
"""

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from pydantic import TypeAdapter, ValidationError

from desim.config import ScenarioConfig, model_at, read_toml
from desim.errors import ConfigError

CONFIG_FILE = "config.resolved.toml"
SUMMARY_FILE = "summary.json"


def read_table(
    folder: str | Path,
    name: str,
    columns: Sequence[str],
    *,
    filters: list[tuple] | None = None,
    all_columns: bool = False,
) -> pd.DataFrame | None:
    """`<folder>/<name>.parquet` as a DataFrame of `columns`, or of every column with all_columns=True.

    `columns` and the columns `filters` name (pyarrow filters, e.g. [("event", "=", "rx")]) must be in
    the table. None if the file is absent; a ConfigError naming the file if it cannot be read or
    lacks one of them.
    """
    path = Path(folder) / f"{name}.parquet"
    if not path.exists():
        return None
    needed = list(dict.fromkeys([*columns, *(f[0] for f in filters or ())]))
    try:
        present = pq.read_schema(path).names
        missing = [c for c in needed if c not in present]
        if missing:
            raise ConfigError(f"{path}: missing columns {', '.join(missing)} (has: {', '.join(present)})")
        table = pq.read_table(path, columns=None if all_columns else list(columns), filters=filters)
        return table.to_pandas()
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise ConfigError(f"{path}: not a readable Parquet table ({_first_line(exc)})") from None


def read_json_object(path: Path) -> dict | None:
    """A JSON file holding one object (e.g. summary.json); None if the file is absent."""
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: invalid JSON ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read ({_first_line(exc)})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a JSON object {{...}}, got {type(data).__name__}")
    return data


def read_toml_table(path: Path) -> dict | None:
    """A TOML file's table (desim.config.read_toml: one-line errors); None if the file is absent."""
    return read_toml(path) if path.exists() else None


def read_run_config(folder: str | Path) -> tuple[dict, Path]:
    """A run's config.resolved.toml ({} if absent: every key then takes desim.config's default) and its
    path, for `config_value`."""
    path = Path(folder) / CONFIG_FILE
    return read_toml_table(path) or {}, path


def config_value(config: dict, key: str, path: Path):
    """The value of dotted `key` (e.g. "fusion.window_s") in a resolved config, checked against its field
    in desim.config (type and bounds); the field's default where the key is absent.

    `path` names the file in errors.
    """
    *sections, name = key.split(".")
    model = model_at(ScenarioConfig, tuple(sections))
    if model is None or name not in model.model_fields:
        raise KeyError(f"{key} is not a key of desim.config.ScenarioConfig")
    field = model.model_fields[name]
    node = config
    for i, part in enumerate(sections):
        node = node.get(part, {})
        if not isinstance(node, dict):
            raise ConfigError(f"{path}: {'.'.join(sections[: i + 1])}: expected a table, got {node!r}")
    if name not in node:
        return field.get_default(call_default_factory=True)
    try:
        return TypeAdapter(Annotated[field.annotation, field]).validate_python(node[name])
    except ValidationError as exc:
        message = exc.errors()[0]["msg"]
        raise ConfigError(f"{path}: {key}: {message} (got {node[name]!r})") from None


def _first_line(exc: BaseException) -> str:
    """The first line of an exception's message, unprintable characters as "?" (the error is one line)."""
    text = str(exc).strip()
    line = text.splitlines()[0] if text else type(exc).__name__
    return "".join(c if c.isprintable() else "?" for c in line)
