"""One run: config -> SUMO + kernel -> a complete run folder, or nothing at all.

The run writes into a hidden temporary folder beside the target and renames it when complete,
so a failed or interrupted run leaves no half-written folder (DESIGN: nothing is lost). With
`overwrite`, an existing folder is replaced only once the new run has succeeded.
"""

import math
import os
import shutil
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import pyarrow as pa
import tomli_w

from desim import __version__
from desim.apps.base import Application
from desim.apps.host import ApplicationHost
from desim.config import ScenarioConfig
from desim.errors import ConfigError
from desim.experiment.assemble import RunParts, assemble
from desim.kernel.env import TIME_RESOLUTION_S, Kernel, collector_for_the_event_loop
from desim.recorder import write_summary
from desim.sumo import sumocfg
from desim.sumo.bridge import SumoBridge, sumo_version
from desim.sumo.demand import write_routes
from desim.truth.ssm import ssm_args
from desim.truth.ttc import LEADER_RANGE_M

Progress = Callable[[float, int], None]
"""Called about once per simulated second with (sim_time_s, vehicles in the network)."""

TRACE_SCHEMA = {"time_s": pa.float64(), "priority": pa.int8(), "label": pa.string()}

Component = Callable[[RunParts], object]
"""Builds a user part of a run from the built parts (typed: RunParts) before SUMO starts; it hooks
itself on (stepper hooks, schedules, radio subscriptions). Its `finish()`, if any, is called after the
run and its `summary()` adds keys to summary.json (a key another part already gives is an error)."""


def run_one(
    config: ScenarioConfig,
    out_dir: Path,
    *,
    overwrite: bool = False,
    progress: Progress | None = None,
    components: tuple[Component, ...] = (),
    notes: Callable[[str], None] | None = None,
    applications: Sequence[Application] = (),
) -> dict[str, object]:
    """Run one scenario into `out_dir` with the given user components; returns the summary. `notes` is
    told what desim changed in a foreign SUMO configuration (see desim.sumo.sumocfg), once per note.
    `applications` (desim.apps) are hosted after the scenario's own `[[applications]]` (new instances)."""
    out_dir = Path(out_dir).resolve()
    if out_dir.exists() and not overwrite:
        raise ConfigError(f"--out: {out_dir} already exists; choose another folder or pass --overwrite")
    tmp = temporary_folder(out_dir, os.getpid())
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        hosted = [spec.build() for spec in config.applications] + list(applications)
        if hosted:
            components = (*components, lambda parts: ApplicationHost(parts, hosted))
        summary = _simulate(config, tmp, progress, tuple(components), notes or _ignore)
        if out_dir.exists():
            shutil.rmtree(out_dir)
        tmp.rename(out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return summary


def temporary_folder(out_dir: Path, pid: int) -> Path:
    """The hidden folder a run of process `pid` writes into before it is renamed to out_dir."""
    return out_dir.parent / f".{out_dir.name}.incomplete-{pid}"


def _ignore(_note: str) -> None:
    pass


def last_step_s(duration_s: float, step_length_s: float) -> float:
    """Run time of the stepper's last step when no earlier end comes: the first k * step >= duration_s
    (desim.sumo.stepper); SUMO's --end is begin + this, so that meandata intervals close with the run."""
    return math.ceil((duration_s - TIME_RESOLUTION_S) / step_length_s) * step_length_s


def _simulate(
    config: ScenarioConfig,
    folder: Path,
    progress: Progress | None,
    components: tuple[Component, ...],
    notes: Callable[[str], None],
) -> dict[str, object]:
    resolved = config.model_dump(mode="json", exclude_none=True)
    (folder / "config.resolved.toml").write_text(tomli_w.dumps(resolved))
    kernel = Kernel(config.simulation.seed, trace=config.output.trace)
    planned_ids, route_files = None, []
    if config.demand is not None:
        route_files = [folder / "routes.rou.xml"]
        planned_ids = write_routes(
            config.demand, config.scenario.sumo_config, kernel.rng.stream("demand"), route_files[0]
        )
    bridge = _bridge(config, kernel, folder, route_files, notes)
    parts = assemble(config, kernel=kernel, bridge=bridge, folder=folder, planned_ids=planned_ids)
    try:
        summary = _run_parts(config, parts, components, progress)
    except BaseException:
        parts.recorder.abort()  # the flushed row groups stay readable; run_one then drops the folder
        raise
    write_summary(folder, summary)
    return summary


def _run_parts(
    config: ScenarioConfig, parts: RunParts, components: tuple[Component, ...], progress: Progress | None
) -> dict[str, object]:
    """Simulate with the assembled parts; the tables are closed (written) when it returns."""
    kernel, bridge = parts.kernel, parts.bridge
    parts.extra.extend(build(parts) for build in components)
    if progress is not None:
        _report_progress(parts, progress)
    wall_start = time.perf_counter()
    bridge.start()
    try:
        parts.stepper.start()
        with collector_for_the_event_loop():
            kernel.run(until=parts.stepper.finished)
    finally:
        bridge.close()
    wall_s = time.perf_counter() - wall_start
    for part in parts.finishing():
        part.finish()
    if kernel.trace is not None:
        times, priorities, labels = zip(*kernel.trace, strict=True) if kernel.trace else ((), (), ())
        parts.recorder.table("trace", TRACE_SCHEMA).extend(time_s=times, priority=priorities, label=labels)
    summary = {
        "scenario": config.scenario.name,
        "seed": config.simulation.seed,
        "sim_time_s": round(kernel.now, 6),
        "steps": parts.stepper.steps,
        "step_length_s": config.simulation.step_length_s,
        "ended_by": parts.stepper.ended_by,
        "wall_time_s": round(wall_s, 3),
        "real_time_factor": round(kernel.now / wall_s, 2) if wall_s > 0 else None,
        **merged_summaries(parts.summarising()),
        "desim_version": __version__,
        "sumo_version": sumo_version(),
    }
    parts.recorder.close()
    return summary


def _bridge(
    config: ScenarioConfig,
    kernel: Kernel,
    folder: Path,
    route_files: list[Path],
    notes: Callable[[str], None],
) -> SumoBridge:
    """The run's SUMO, started from the run's copy of the configuration (desim.sumo.sumocfg)."""
    prepared = sumocfg.prepare(config.scenario.sumo_config, folder, config.sumo.extra_args)
    sumocfg.write_readme(prepared, folder / "sumo")
    for text in prepared.notes():
        notes(text)
    step_s = config.simulation.step_length_s
    return SumoBridge(
        prepared.path,
        step_s,
        begin_s=prepared.begin_s,
        end_s=prepared.begin_s + last_step_s(config.simulation.duration_s, step_s),
        seed=kernel.rng.integer("sumo"),
        log_path=folder / "sumo.log",
        route_files=route_files,
        collision_action=config.sumo.collision_action,
        check_junctions=config.sumo.check_junctions,
        extra_args=ssm_args(config.truth, folder) + list(prepared.extra_args),
        leader_range_m=LEADER_RANGE_M if config.truth.conflicts == "ttc" else None,
    )


def merged_summaries(parts: list) -> dict[str, object]:
    """The summary() keys of every part, in order; a key two parts give is an error naming both."""
    merged: dict[str, object] = {}
    owner: dict[str, str] = {}
    for part in parts:
        for key, value in part.summary().items():
            if key in owner or key in RUN_KEYS:
                first = owner.get(key, "the run")
                raise ValueError(f"summary key {key!r} is given by both {first} and {type(part).__name__}")
            merged[key], owner[key] = value, type(part).__name__
    return merged


RUN_KEYS = frozenset(
    (
        "scenario",
        "seed",
        "sim_time_s",
        "steps",
        "step_length_s",
        "ended_by",
        "wall_time_s",
        "real_time_factor",
    )
    + ("desim_version", "sumo_version")
)
"""summary.json keys the run itself writes."""


def _report_progress(parts: RunParts, progress: Progress) -> None:
    every = max(int(round(1.0 / parts.stepper.step_length_s)), 1)

    def hook(_data) -> None:
        if parts.stepper.steps % every == 0:
            progress(parts.kernel.now, parts.world.n)

    parts.stepper.step_hooks.append(hook)
