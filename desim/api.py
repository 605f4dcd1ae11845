"""The Python API: `desim.run`, `desim.sweep`, `desim.load` and the `Run` they return.

    import desim
    run = desim.run("lane_change/setting1", seed=3, duration_s=60, set={"roles.av_share": 0.5})
    run.summary["pdr_cch"], run.table("messages")   # summary.json as a dict, a table as pandas

Errors are the CLI's one-line desim.ConfigError / desim.SumoError / desim.ApplicationError.
"""

import json
import tempfile
from collections.abc import Callable, Mapping, Sequence
from functools import cached_property
from pathlib import Path

import pandas as pd
from pydantic import ValidationError

from desim.apps.base import Application
from desim.config import ScenarioConfig, load_scenario
from desim.errors import ConfigError

Scenario = str | Path | ScenarioConfig
"""A built-in name ("lane_change/setting1"), a scenario .toml or a SUMO .sumocfg path, or a config."""


class Run:
    """A complete run folder: its summary, resolved config and tables (read from Parquet when asked)."""

    def __init__(self, path: str | Path):
        self.path = Path(path).resolve()
        """The run folder (a temporary one for desim.run(out=None): copy or move it to keep it)."""
        if not (self.path / "summary.json").is_file():
            raise ConfigError(f"load: {self.path} is not a complete run folder (no summary.json)")

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r})"

    @cached_property
    def summary(self) -> dict[str, object]:
        """summary.json (flat keys, README "Output")."""
        return json.loads((self.path / "summary.json").read_text())

    @cached_property
    def config(self) -> ScenarioConfig:
        """The resolved configuration the run used (config.resolved.toml)."""
        config, _ = load_scenario(str(self.path / "config.resolved.toml"))
        return config

    @property
    def tables(self) -> list[str]:
        """Names of the run's tables (messages, detections, positions, ...)."""
        return sorted(p.stem for p in self.path.glob("*.parquet"))

    def table(self, name: str, columns: Sequence[str] | None = None) -> pd.DataFrame:
        """Table `name` as a pandas DataFrame, read now from <name>.parquet (only `columns` if given)."""
        path = self.path / f"{name}.parquet"
        if not path.is_file():
            raise ConfigError(f"table: no table {name!r} in {self.path}; tables: {', '.join(self.tables)}")
        return pd.read_parquet(path, columns=list(columns) if columns is not None else None)


def _overrides(seed: int | None, duration_s: float | None, values: Mapping[str, object]) -> list[str]:
    """`--set` texts of the keyword arguments (values as TOML, as the CLI reads them)."""
    from desim.experiment.sweep import toml_value

    texts = [f"{key}={toml_value(value)}" for key, value in values.items()]
    if seed is not None:
        texts.append(f"simulation.seed={seed}")
    if duration_s is not None:
        texts.append(f"simulation.duration_s={duration_s}")
    return texts


def scenario_config(
    scenario: Scenario, *, seed: int | None = None, duration_s: float | None = None, set: Mapping = None
) -> ScenarioConfig:
    """The validated config of `scenario` with the overrides (what desim.run would simulate)."""
    overrides = _overrides(seed, duration_s, set or {})
    if isinstance(scenario, ScenarioConfig):
        data = scenario.model_dump(mode="json", exclude_none=True)
        from desim.config import apply_override, parse_override
        from desim.config.validation import format_validation_error

        for text in overrides:
            apply_override(data, *parse_override(text))
        try:
            return ScenarioConfig.model_validate(data)
        except ValidationError as exc:
            raise ConfigError(format_validation_error(exc, ScenarioConfig, "config")) from None
    config, _ = load_scenario(str(scenario), overrides)
    return config


def run(
    scenario: Scenario,
    *,
    seed: int | None = None,
    set: Mapping[str, object] | None = None,
    duration_s: float | None = None,
    out: str | Path | None = None,
    overwrite: bool = False,
    progress: bool | Callable[[float, int], None] = False,
    applications: Sequence[Application] = (),
) -> Run:
    """Run a scenario and return the complete run folder.

    `seed`: run seed (default simulation.seed); `set`: overrides {"dotted.key": value}; `duration_s`:
    simulated seconds at most; `out`: the run folder (None: a new temporary folder, Run.path, which is
    not deleted: move it to keep it, or remove it); `progress`: True prints the simulated time once per
    simulated 10 s, or a callable(sim_time_s, vehicles); `applications`: desim.apps.Application instances
    hosted with the scenario's own (new instances per run).
    """
    from desim.experiment.run import run_one

    config = scenario_config(scenario, seed=seed, duration_s=duration_s, set=set)
    if out is None:
        name = config.scenario.name.replace("/", "-")
        out = Path(tempfile.mkdtemp(prefix=f"desim-{name}-")) / "run"
    report = _printer(config.simulation.duration_s) if progress is True else progress or None
    run_one(config, Path(out), overwrite=overwrite, progress=report, applications=applications)
    return Run(out)


def _printer(duration_s: float) -> Callable[[float, int], None]:
    def report(t_s: float, vehicles: int) -> None:
        if round(t_s) % 10 == 0:
            print(f"t = {t_s:.0f} / {duration_s:.0f} s, {vehicles} vehicles", flush=True)

    return report


def sweep(
    scenario: Scenario,
    *,
    grid: Mapping[str, Sequence[object]],
    repetitions: int = 1,
    seed: int = 1,
    set: Mapping[str, object] | None = None,
    out: str | Path,
    workers: int = 0,
) -> pd.DataFrame:
    """Run every combination of `grid` ({"dotted.key": [values]}) x `repetitions` into out/runs/<run id>
    and return the runs table (one row per run: run id, repetition, seed, grid values, summary keys).

    `scenario`: a built-in name or a scenario file (a config object is not accepted: runs are rebuilt
    from files on the workers); applications go in the scenario (`[[applications]]` or `set`/`grid`
    "applications"). `workers` 0 runs here one after another, n >= 1 on n local Dask processes.
    Complete runs already in `out` are kept.
    """
    from desim.experiment.executors import run_sweep
    from desim.experiment.sweep import make_sweep, toml_value

    if isinstance(scenario, ScenarioConfig):
        raise ConfigError("sweep: scenario: give a built-in name or a scenario file, not a config object")
    data = {
        "sweep": {
            "scenario": str(scenario),
            "repetitions": repetitions,
            "seed": seed,
            "set": [f"{k}={toml_value(v)}" for k, v in (set or {}).items()],
        },
        "grid": {key: list(values) for key, values in grid.items()},
    }
    spec = make_sweep(data, base_dir=Path.cwd(), name=Path(out).name, source="desim.sweep")
    executor = "dask" if workers else "serial"
    return run_sweep(spec, out, executor=executor, workers=max(workers, 1), progress=False)


def load(run_dir: str | Path) -> Run:
    """A complete run folder written earlier (desim run, desim.run or a sweep's runs/<id>)."""
    return Run(run_dir)
