"""One run: config -> SUMO + kernel -> a complete run folder, or nothing at all.

The run writes into a hidden temporary folder beside the target and renames it when complete,
so a failed or interrupted run leaves no half-written folder (DESIGN: nothing is lost). With
`overwrite`, an existing folder is replaced only once the new run has succeeded.
"""

import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow as pa
import tomli_w

from desim import __version__
from desim.config import ScenarioConfig
from desim.control.loop import CONTROL_SCHEMA, AutonomousControl
from desim.errors import ConfigError
from desim.fleet import VEHICLES_SCHEMA, Fleet
from desim.fusion.loop import CooperativeFusion
from desim.kernel.env import Kernel
from desim.net.radio import RadioLayer
from desim.perception.pipeline import Perception
from desim.recorder import Recorder, write_summary
from desim.roles import RoleAssigner
from desim.schedules import Schedules, standard_schedules
from desim.sumo.bridge import SumoBridge, sumo_version
from desim.sumo.demand import write_routes
from desim.sumo.stepper import SumoStepper
from desim.truth.collisions import CollisionLog
from desim.truth.positions import PositionLog
from desim.truth.ssm import ConflictLog, ssm_args
from desim.world import World

Progress = Callable[[float, int], None]
"""Called about once per simulated second with (sim_time_s, vehicles in the network)."""

TRACE_SCHEMA = {"time_s": pa.float64(), "priority": pa.int8(), "label": pa.string()}


@dataclass
class RunContext:
    """Everything a component of a run plugs into."""

    config: ScenarioConfig
    kernel: Kernel
    world: World
    bridge: SumoBridge
    stepper: SumoStepper
    schedules: Schedules
    recorder: Recorder
    folder: Path
    planned_ids: list[str] | None
    """Vehicle ids of the generated demand (None when the SUMO files bring their own vehicles)."""
    parts: list = field(default_factory=list)
    """The components built so far, in order (a later component can find an earlier one here)."""


Component = Callable[[RunContext], object]
"""Builds one part of a run from its context. The part hooks itself onto the stepper or the
schedules; its `finish()`, if any, is called after the run and its `summary()` adds keys."""


def _control(ctx: RunContext) -> AutonomousControl:
    """AutonomousControl on the run's Perception and CooperativeFusion; it drives the AVs (departures,
    arrivals, every LIDAR frame) only when control and perception are both on."""
    perception = next((p for p in ctx.parts if isinstance(p, Perception)), None)
    if perception is None:
        raise TypeError("AutonomousControl needs the run's Perception, built before it")
    fusion = next((p for p in ctx.parts if isinstance(p, CooperativeFusion)), None)
    control = AutonomousControl(
        ctx.config.control,
        world=ctx.world,
        bridge=ctx.bridge,
        table=ctx.recorder.table("control", CONTROL_SCHEMA),
        period_s=ctx.schedules.sensing.period_s,
        perception=perception,
        corrections=fusion.corrections if fusion is not None and fusion.active else None,
        fusion_window_s=ctx.config.fusion.window_s,
    )
    if ctx.config.control.enabled and perception.enabled:
        ctx.stepper.departure_hooks.append(control.on_departure)
        ctx.stepper.arrival_hooks.append(control.on_arrival)
        ctx.schedules.sensing.subscribe(control.on_frame)
    return control


BUILTIN_COMPONENTS: tuple[Component, ...] = (
    CollisionLog,
    ConflictLog,
    PositionLog,
    Perception,
    RadioLayer,
    CooperativeFusion,
    _control,
)


def run_one(
    config: ScenarioConfig,
    out_dir: Path,
    overwrite: bool = False,
    progress: Progress | None = None,
    components: tuple[Component, ...] = (),
) -> dict[str, object]:
    """Run one scenario into `out_dir` with the built-in and the given components; returns the summary."""
    out_dir = Path(out_dir).resolve()
    if out_dir.exists() and not overwrite:
        raise ConfigError(f"--out: {out_dir} already exists; choose another folder or pass --overwrite")
    tmp = out_dir.parent / f".{out_dir.name}.incomplete-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        summary = _simulate(config, tmp, progress, BUILTIN_COMPONENTS + tuple(components))
        if out_dir.exists():
            shutil.rmtree(out_dir)
        tmp.rename(out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return summary


def _simulate(
    config: ScenarioConfig, folder: Path, progress: Progress | None, components: tuple[Component, ...]
) -> dict[str, object]:
    resolved = config.model_dump(mode="json", exclude_none=True)
    (folder / "config.resolved.toml").write_text(tomli_w.dumps(resolved))
    kernel = Kernel(config.simulation.seed, trace=config.output.trace)
    sumocfg = config.scenario.sumo_config
    planned_ids, route_files = None, []
    if config.demand is not None:
        route_files = [folder / "routes.rou.xml"]
        planned_ids = write_routes(config.demand, sumocfg, kernel.rng.stream("demand"), route_files[0])
    bridge = SumoBridge(
        sumocfg,
        config.simulation.step_length_s,
        kernel.rng.integer("sumo"),
        folder / "sumo.log",
        route_files,
        config.sumo.collision_action,
        config.sumo.check_junctions,
        ssm_args(config.truth, folder) + list(config.sumo.extra_args),
    )
    world, recorder = World(), Recorder()
    roles = config.roles
    quota_ids = planned_ids if roles.assignment == "quota" else None
    assigner = RoleAssigner(
        roles.av_share, roles.connected_share, roles.bad_sensor_share, kernel.rng, quota_ids
    )
    fleet = Fleet(
        assigner,
        config.traffic.stop_runner_share,
        kernel.rng,
        bridge,
        recorder.table("vehicles", VEHICLES_SCHEMA),
    )
    stepper = SumoStepper(kernel, bridge, world, config.simulation.duration_s, fleet)
    schedules = standard_schedules(kernel, world, config.schedules)
    stepper.column_hooks.append(schedules.phase_columns)
    stepper.arrival_hooks.append(fleet.on_arrival)
    ctx = RunContext(config, kernel, world, bridge, stepper, schedules, recorder, folder, planned_ids)
    ctx.parts.append(fleet)
    for build in components:
        ctx.parts.append(build(ctx))
    parts = ctx.parts
    if progress is not None:
        _report_progress(ctx, progress)
    wall_start = time.perf_counter()
    bridge.start()
    try:
        stepper.start()
        kernel.run(until=stepper.finished)
    finally:
        bridge.close()
    wall_s = time.perf_counter() - wall_start
    for part in parts:
        if hasattr(part, "finish"):
            part.finish()
    if kernel.trace is not None:
        times, priorities, labels = zip(*kernel.trace, strict=True) if kernel.trace else ((), (), ())
        recorder.table("trace", TRACE_SCHEMA).extend(time_s=times, priority=priorities, label=labels)
    summary = {
        "scenario": config.scenario.name,
        "seed": config.simulation.seed,
        "sim_time_s": round(kernel.now, 6),
        "steps": stepper.steps,
        "step_length_s": config.simulation.step_length_s,
        "ended_by": stepper.ended_by,
        "wall_time_s": round(wall_s, 3),
        "real_time_factor": round(kernel.now / wall_s, 2) if wall_s > 0 else None,
        **{k: v for part in parts if hasattr(part, "summary") for k, v in part.summary().items()},
        "desim_version": __version__,
        "sumo_version": sumo_version(),
    }
    recorder.write(folder)
    write_summary(folder, summary)
    return summary


def _report_progress(ctx: RunContext, progress: Progress) -> None:
    every = max(int(round(1.0 / ctx.stepper.step_length_s)), 1)

    def hook(_data) -> None:
        if ctx.stepper.steps % every == 0:
            progress(ctx.kernel.now, ctx.world.n)

    ctx.stepper.step_hooks.append(hook)
