"""Sweep files: a base scenario, a grid of dotted keys and a repetition count -> one RunSpec per run.

    [sweep]
    scenario = "lane_change/setting1"      # relative to this file, or a built-in name
    repetitions = 10
    seed = 1                               # base seed; repetition r runs with repetition_seed(seed, r)
    set = ["simulation.duration_s=60"]     # fixed overrides, as for `desim run --set`

    [grid]                                 # every combination of these values (TOML values)
    "radio.cch.tx_power_dbm" = [10, 20, 23]
    "radio.cch.pathloss" = [{ type = "free_space" }, { type = "two_ray_interference" }]

Repetition r has the same seed at every grid point (common random numbers), so variants compare
pairwise. A run id is a short blake2b hash of the resolved config and the repetition; it does not
depend on the order of the grid keys or of their values, so a sweep can be edited and run again
into the same folder and its complete runs are kept.
"""

import hashlib
import itertools
import json
import math
import os
import re
from dataclasses import dataclass, field
from datetime import date, datetime, time
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from desim.config import (
    SCENARIO_ROOT,
    ScenarioConfig,
    builtin_scenarios,
    format_validation_error,
    load_scenario,
    parse_override,
    read_toml,
)
from desim.errors import ConfigError

SEED_KEY = "simulation.seed"
ID_IGNORED_SECTIONS = ("output",)
"""Config sections that change what is recorded, not what is simulated: left out of run ids."""
RUN_ID_BYTES = 6  # 12 hex digits: collisions are negligible below millions of runs


class SweepSection(BaseModel):
    model_config = ConfigDict(extra="forbid")
    scenario: str = Field(min_length=1)
    """Base scenario: a .toml/.sumocfg path relative to the sweep file, or a built-in name."""
    repetitions: int = Field(1, ge=1, le=100_000)
    seed: int = Field(1, ge=0, lt=2**32)
    """Base seed; the seed of repetition r derives from it and r only."""
    overrides: list[str] = Field([], alias="set")
    """Fixed overrides "dotted.key=value" applied to every run before the grid values."""


class SweepFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    sweep: SweepSection
    grid: dict[str, list[Any]] = {}
    """Dotted config key -> the values it takes (TOML values: numbers, strings, inline tables...)."""


@dataclass
class Sweep:
    """A loaded sweep: the scenario file it varies, its repetitions, fixed overrides and grid."""

    name: str
    scenario: Path
    """The resolved scenario file (.toml or .sumocfg)."""
    repetitions: int = 1
    seed: int = 1
    overrides: list[str] = field(default_factory=list)
    grid: dict[str, list] = field(default_factory=dict)
    source: str = "sweep"
    """Where the sweep came from (its file), for error messages."""
    _runs: list | None = field(default=None, repr=False, compare=False)

    @property
    def size(self) -> int:
        """Number of runs: grid points x repetitions."""
        return math.prod(len(v) for v in self.grid.values()) * self.repetitions


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its id, the overrides that make its config, its grid point and seed."""

    run_id: str
    overrides: tuple[str, ...]
    """Everything on top of the scenario file, `desim run --set` style (the seed last)."""
    point: dict[str, Any]
    """Grid key -> value of this run (as written in the sweep file)."""
    repetition: int
    seed: int
    config: ScenarioConfig = field(repr=False, compare=False)


def repetition_seed(base_seed: int, repetition: int) -> int:
    """Seed of repetition r: blake2b of (base seed, r) -> [0, 2^32); the same at every grid point."""
    digest = hashlib.blake2b(f"desim.sweep:{base_seed}:{repetition}".encode(), digest_size=4).digest()
    return int.from_bytes(digest, "big")


def run_id(config: ScenarioConfig, repetition: int, scenario: Path) -> str:
    """Short stable id of a run: blake2b of its resolved config (minus output-only fields) and repetition.

    The SUMO configuration path enters relative to the scenario file, so ids survive moving the tree.
    """
    data = config.model_dump(exclude=set(ID_IGNORED_SECTIONS))
    if not data["applications"]:
        del data["applications"]  # ids of runs without applications stay as they were before them
    sumocfg = Path(data["scenario"]["sumo_config"])
    data["scenario"]["sumo_config"] = Path(os.path.relpath(sumocfg, Path(scenario).parent)).as_posix()
    text = json.dumps({"config": data, "repetition": repetition}, sort_keys=True, default=str)
    return hashlib.blake2b(text.encode(), digest_size=RUN_ID_BYTES).hexdigest()


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file (every grid point is loaded once); ConfigError on bad input."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"sweep: file not found: {path}")
    data = read_toml(path)
    sweep = make_sweep(data, base_dir=path.parent, name=path.stem, source=str(path))
    return sweep


def make_sweep(data: dict, base_dir: str | Path = ".", name: str = "sweep", source: str = "sweep") -> Sweep:
    """A sweep from the contents of a sweep file (a dict), validated up front like load_sweep."""
    if isinstance(data.get("grid"), dict):
        data = {**data, "grid": _flatten(data["grid"])}
    try:
        model = SweepFile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, SweepFile, source)) from None
    spec = model.sweep
    sweep = Sweep(
        name=name,
        scenario=_resolve_scenario(spec.scenario, Path(base_dir), source),
        repetitions=spec.repetitions,
        seed=spec.seed,
        overrides=list(spec.overrides),
        grid=dict(model.grid),
        source=source,
    )
    _check_keys(sweep)
    expand(sweep)
    return sweep


def expand(sweep: Sweep, notes: list[str] | None = None) -> list[RunSpec]:
    """All runs of the sweep, repetition by repetition (so early results already pair up).

    Every grid point is validated with load_scenario; the first bad one raises ConfigError
    naming the point and the field. Notes of load_scenario (e.g. step length) go to `notes`.
    """
    if sweep._runs is None:
        sweep._runs = _expand(sweep, notes if notes is not None else [])
    return list(sweep._runs)


def _expand(sweep: Sweep, notes: list[str]) -> list[RunSpec]:
    keys = list(sweep.grid)
    points = [dict(zip(keys, values, strict=True)) for values in itertools.product(*sweep.grid.values())]
    bases: list[tuple[dict, list[str], ScenarioConfig]] = []
    for point in points:
        grid_overrides = [f"{key}={toml_value(value)}" for key, value in point.items()]
        overrides = sweep.overrides + grid_overrides
        try:
            config, point_notes = load_scenario(str(sweep.scenario), overrides)
        except ConfigError as exc:
            raise ConfigError(f"{sweep.source}: grid point {_show(point)}: {exc}") from None
        notes += [n for n in point_notes if n not in notes]
        bases.append((point, overrides, config))
    runs, seen = [], {}
    for repetition in range(sweep.repetitions):
        seed = repetition_seed(sweep.seed, repetition)
        for point, overrides, base in bases:
            config = base.model_copy(deep=True)
            config.simulation.seed = seed
            rid = run_id(config, repetition, sweep.scenario)
            if rid in seen:
                raise ConfigError(
                    f"{sweep.source}: grid: points {_show(seen[rid])} and {_show(point)} give the same "
                    "config; remove one of the duplicate values"
                )
            seen[rid] = point
            full = (*overrides, f"{SEED_KEY}={seed}")
            runs.append(RunSpec(rid, full, dict(point), repetition, seed, config))
    return runs


def resolved_toml(sweep: Sweep, runs: list[RunSpec]) -> str:
    """sweep.resolved.toml: the sweep with its scenario as an absolute path (loadable again), and
    one comment line per run: id, repetition, seed, grid point."""
    import tomli_w

    body = {
        "sweep": {
            "scenario": str(sweep.scenario),
            "repetitions": sweep.repetitions,
            "seed": sweep.seed,
            "set": list(sweep.overrides),
        },
        "grid": sweep.grid,
    }
    lines = [f"# desim sweep {sweep.name}: {len(runs)} runs (run_id repetition seed grid point)"]
    lines += [f"# {r.run_id} {r.repetition} {r.seed} {_show(r.point)}" for r in runs]
    return "\n".join(lines) + "\n" + tomli_w.dumps(body)


def toml_value(value: object) -> str:
    """A TOML value (as tomllib reads it) back as TOML text, e.g. {type = "free_space"}."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, datetime | date | time):
        return value.isoformat()
    raise ConfigError(f"grid: cannot write {value!r} as a TOML value")


def _toml_string(text: str) -> str:
    escaped = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}
    out = []
    for ch in text:
        if ch in escaped:
            out.append(escaped[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_string(key)


def _show(point: dict) -> str:
    return "{" + ", ".join(f"{k}={toml_value(v)}" for k, v in point.items()) + "}" if point else "{}"


def _resolve_scenario(scenario: str, base_dir: Path, source: str) -> Path:
    path = base_dir / scenario
    if path.is_file():
        return path.resolve()
    builtin = SCENARIO_ROOT / f"{scenario}.toml"
    if builtin.is_file():
        return builtin
    raise ConfigError(
        f"{source}: sweep.scenario: {scenario!r} is neither a file (relative to {base_dir.resolve()}) "
        "nor a built-in scenario; built-ins: "
        + ", ".join(n for n in builtin_scenarios() if not n.startswith("studies/"))
    )


def _check_keys(sweep: Sweep) -> None:
    """Grid keys: dotted, with values, not the seed, not also fixed in `set`, not nested in each other."""
    fixed = {}
    for text in sweep.overrides:
        try:
            parts, _ = parse_override(text)
        except ConfigError as exc:
            raise ConfigError(f"{sweep.source}: sweep.set: {exc}") from None
        fixed[".".join(parts)] = text
    for key in list(fixed) + list(sweep.grid):
        if key == SEED_KEY:
            where = "sweep.set" if key in fixed else f"grid.{key}"
            raise ConfigError(
                f"{sweep.source}: {where}: {SEED_KEY} is chosen by the sweep (sweep.seed, one seed per "
                "repetition); set sweep.seed instead"
            )
    for key, values in sweep.grid.items():
        parts = key.split(".")
        if not all(p.strip() == p and p for p in parts):
            raise ConfigError(
                f"{sweep.source}: grid.{key}: expected a dotted config key, e.g. roles.av_share"
            )
        if not values:
            raise ConfigError(f"{sweep.source}: grid.{key}: give at least one value")
        if key in fixed:
            raise ConfigError(f"{sweep.source}: grid.{key}: also fixed in sweep.set ({fixed[key]!r})")
        for value in values:
            text = toml_value(value)
            if toml_value(parse_override(f"{key}={text}")[1]) != text:
                raise ConfigError(f"{sweep.source}: grid.{key}: cannot pass {value!r} as an override")
    for a, b in itertools.permutations(sweep.grid, 2):
        if b.startswith(a + "."):
            raise ConfigError(f"{sweep.source}: grid.{b}: inside grid.{a}; vary one or the other")


def _flatten(grid: dict, prefix: str = "") -> dict:
    """Unquoted dotted keys (`radio.cch.tx_power_dbm = [...]`) are nested TOML tables: flatten them."""
    flat = {}
    for key, value in grid.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat
