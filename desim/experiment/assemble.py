"""The composition root of a run: every part built with the collaborators it uses, and wired.

This is the only place that knows how the parts fit. Wiring order matters where parts share an instant:
  - sensing schedule: perception first, then the track-consistency grading, then control (it drives on
    the tracks of this frame);
  - bsm schedule: the radio's BSM sender (with the simulated BSMs of the AVs that sent);
  - superframe schedule: the radio's superframe sender (perception labels tracks and builds the object
    list), then the LIDAR truth snapshot, then fusion (it evaluates evaluation_delay_s later);
  - departures: the fleet draws each vehicle's role first (the stepper's Assigner), then the radio gives
    it a device and control takes AVs on.
A part that is off is still built, unwired, so that its summary keys exist.
"""

from dataclasses import dataclass, field
from pathlib import Path

from desim.config import ScenarioConfig
from desim.control.loop import CONTROL_SCHEMA, AutonomousControl
from desim.experiment.radio_assembly import assemble_radio
from desim.fleet import VEHICLES_SCHEMA, Fleet
from desim.fusion.loop import CooperativeFusion
from desim.kernel.env import Kernel
from desim.net.radio import Radio
from desim.net.record_level import RecordLevel
from desim.net.senders.planned_bsm import PlannedBsms
from desim.perception.ekf import process_noise_q_m2ps3
from desim.perception.oracle import OracleObjects
from desim.perception.pipeline import Perception
from desim.recorder import Recorder
from desim.roles import RoleAssigner
from desim.schedules import Schedules, standard_schedules
from desim.sumo.bridge import SumoBridge
from desim.sumo.stepper import SumoStepper
from desim.truth.case_c import CASE_C_SCHEMA, CaseCGrading
from desim.truth.collisions import COLLISIONS_SCHEMA, CollisionLog
from desim.truth.consistency import TrackConsistency
from desim.truth.fn_events import DETECTIONS_SCHEMA, GHOSTS_SCHEMA, HEALTH_SCHEMA, FnGrading
from desim.truth.positions import POSITIONS_SCHEMA, PositionLog
from desim.truth.ssm import CONFLICTS_SCHEMA, ConflictLog
from desim.truth.ttc import TtcConflicts
from desim.truth.visibility import Visibility
from desim.world import World


@dataclass
class Core:
    """What every part of a run is built around."""

    config: ScenarioConfig
    kernel: Kernel
    world: World
    bridge: SumoBridge
    stepper: SumoStepper
    schedules: Schedules
    recorder: Recorder


@dataclass
class RunParts(Core):
    """The built parts of one run, typed: what a user component (run_one(components=...)) may use."""

    folder: Path
    fleet: Fleet
    perception: Perception
    radio: Radio
    fusion: CooperativeFusion
    grading: FnGrading
    case_c: CaseCGrading
    control: AutonomousControl
    collisions: CollisionLog
    conflicts: ConflictLog | TtcConflicts
    positions: PositionLog
    consistency: TrackConsistency
    extra: list = field(default_factory=list)
    """User components, in the order given (each may have finish() and summary())."""

    def summarising(self) -> list:
        """The parts whose summary() keys go into summary.json, in key order."""
        built_in = [self.fleet, self.collisions, self.conflicts, self.perception, self.radio]
        built_in += [self.consistency, self.grading, self.case_c, self.fusion, self.control]
        return built_in + [p for p in self.extra if hasattr(p, "summary")]

    def finishing(self) -> list:
        """The parts whose finish() runs after the simulation (tables written from what they kept)."""
        return [self.fleet, self.conflicts, self.radio, *(p for p in self.extra if hasattr(p, "finish"))]


def assemble(
    config: ScenarioConfig, *, kernel: Kernel, bridge: SumoBridge, folder: Path, planned_ids
) -> RunParts:
    """Build and wire every part of a run (SUMO not started yet). `planned_ids`: the generated demand's
    vehicle ids (role quotas), None when the SUMO files bring their own vehicles."""
    world, recorder = World(), Recorder(folder)
    fleet = _fleet(config, kernel, bridge, recorder, planned_ids)
    stepper = SumoStepper(kernel, bridge, world, config.simulation.duration_s, fleet)
    schedules = standard_schedules(kernel, world, config.schedules)
    stepper.column_hooks.append(schedules.phase_columns)
    stepper.arrival_hooks.append(fleet.on_arrival)
    core = Core(config, kernel, world, bridge, stepper, schedules, recorder)
    collisions, conflicts, positions = _truth_logs(core, folder)
    visibility = Visibility(world, keep_s=config.fusion.window_s + config.fusion.evaluation_delay_s)
    q_m2ps3 = process_noise_q_m2ps3(schedules.sensing.period_s, config.perception.accel_sigma_mps2)
    perception = Perception(
        config.perception,
        world=world,
        rng=kernel.rng.stream("perception.noise"),
        period_s=schedules.sensing.period_s,
        q_m2ps3=q_m2ps3,
        frame_truth=visibility,
    )
    consistency = TrackConsistency(world=world, perception=perception)
    if perception.enabled:
        schedules.sensing.subscribe(perception.sense)
        schedules.sensing.subscribe(consistency.on_frame)
    radio = _radio(core, perception)
    fusion, grading, case_c = _fusion(core, perception, radio, visibility, q_m2ps3)
    control = _control(core, perception, fusion.corrections if perception.enabled and radio.enabled else None)
    built = {"fleet": fleet, "perception": perception, "radio": radio, "fusion": fusion}
    built |= {"grading": grading, "case_c": case_c}
    logs = {"collisions": collisions, "conflicts": conflicts, "positions": positions}
    logs["consistency"] = consistency
    return RunParts(**vars(core), folder=folder, control=control, **built, **logs)


def _fleet(
    config: ScenarioConfig, kernel: Kernel, bridge: SumoBridge, recorder: Recorder, planned_ids
) -> Fleet:
    roles = config.roles
    assigner = RoleAssigner(
        roles.av_share,
        roles.connected_share,
        roles.bad_sensor_share,
        kernel.rng,
        planned_ids if roles.assignment == "quota" else None,
    )
    table = recorder.table("vehicles", VEHICLES_SCHEMA)
    return Fleet(assigner, config.traffic.stop_runner_share, kernel.rng, bridge, table)


def _truth_logs(core: Core, folder: Path) -> tuple:
    """Collisions, conflicts (desim's TTC or SUMO's SSM device) and positions from SUMO (step hooks)."""
    config, recorder, stepper = core.config, core.recorder, core.stepper
    collisions = CollisionLog(recorder.table("collisions", COLLISIONS_SCHEMA))
    stepper.step_hooks.append(collisions.on_step)
    table = recorder.table("conflicts", CONFLICTS_SCHEMA)
    if config.truth.conflicts == "ttc":
        conflicts = TtcConflicts(
            world=core.world, bridge=core.bridge, table=table, threshold_s=config.truth.ttc_threshold_s
        )
        name, dtype, default, hook = TtcConflicts.column(core.bridge)
        core.world.add_static_column(name, dtype, default)
        stepper.column_hooks.append(hook)
        stepper.step_hooks.append(conflicts.on_step)
    else:
        conflicts = ConflictLog(
            enabled=config.truth.conflicts == "ssm", folder=folder, table=table, begin_s=core.bridge.begin_s
        )
    positions = PositionLog(
        world=core.world,
        offset_s=config.fusion.evaluation_delay_s,
        step_length_s=config.simulation.step_length_s,
        table=recorder.table("positions", POSITIONS_SCHEMA),
        hz=config.output.positions_hz,
    )
    if config.output.positions:
        stepper.step_hooks.append(positions.on_step)
    return collisions, conflicts, positions


def _radio(core: Core, perception: Perception) -> Radio:
    """The radio with superframes of tracks (or, perception off, of the oracle), wired to the schedules."""
    cfg, sensing, kernel = core.config.radio, core.config.perception, core.kernel
    oracle = OracleObjects(
        core.world,
        kernel.rng.stream("perception.oracle"),
        range_m=sensing.max_range_m,
        sigma_m=sensing.oracle_sigma_m,
        bad_variance_factor=sensing.bad_variance_factor,
    )
    out = core.config.output
    radio = assemble_radio(
        cfg,
        kernel=kernel,
        world=core.world,
        recorder=core.recorder,
        level=RecordLevel(level=out.receptions, sample_one_in=out.receptions_sample_one_in),
        geo_origin_deg=core.bridge.geo_origin_deg,
        objects=perception if perception.enabled else oracle,
        tracks=perception if perception.enabled and cfg.simulated_bsms else None,
    )
    if radio.enabled:
        core.stepper.departure_hooks.append(radio.on_departure)
        core.stepper.arrival_hooks.append(radio.on_arrival)
        core.schedules.bsm.subscribe(radio.bsm_sender.on_schedule)
        core.schedules.bsm.subscribe_plan(radio.bsm_sender.on_plan)
        core.schedules.bsm.executor = PlannedBsms(
            kernel=kernel,
            schedule=core.schedules.bsm,
            sender=radio.bsm_sender,
            router=radio.kit.out,
            dsrc=radio.dsrc,
        )
        core.schedules.superframe.subscribe(radio.superframe_sender.on_schedule)
    return radio


def _fusion(core: Core, perception: Perception, radio: Radio, visibility: Visibility, q_m2ps3: float):
    """Fusion and its graders (FN events, case c); wired (superframes in, evaluations at the superframe
    schedule) when there are tracks and a radio."""
    config, recorder = core.config, core.recorder
    grading = FnGrading(
        world=core.world,
        visibility=visibility,
        range_m=config.perception.max_range_m,
        detections=recorder.table("detections", DETECTIONS_SCHEMA),
        health=recorder.table("health", HEALTH_SCHEMA),
        ghosts=recorder.table("ghosts", GHOSTS_SCHEMA),
    )
    case_c = CaseCGrading(core.world, recorder.table("case_c", CASE_C_SCHEMA))
    fusion = CooperativeFusion(
        config.fusion,
        kernel=core.kernel,
        world=core.world,
        local_maps=perception,
        range_m=config.perception.max_range_m,
        q_m2ps3=q_m2ps3,
        outs=(grading, case_c),
    )
    if perception.enabled and radio.enabled:
        if config.perception.bsm_labels:
            radio.subscribe("bsm", perception.heard)
        radio.subscribe("superframe", fusion.on_superframe)
        core.schedules.superframe.subscribe(visibility.on_superframe_instant)
        core.schedules.superframe.subscribe(fusion.on_superframe_instant)
        core.schedules.sensing.subscribe(fusion.on_frame)
    return fusion, grading, case_c


def _control(core: Core, perception: Perception, corrections) -> AutonomousControl:
    """AVs driving on their perception (and on fusion's corrections when fusion runs)."""
    config = core.config
    control = AutonomousControl(
        config.control,
        world=core.world,
        bridge=core.bridge,
        table=core.recorder.table("control", CONTROL_SCHEMA),
        period_s=core.schedules.sensing.period_s,
        perception=perception,
        corrections=corrections,
        fusion_window_s=config.fusion.window_s,
    )
    if config.control.enabled and perception.enabled:
        core.stepper.departure_hooks.append(control.on_departure)
        core.stepper.arrival_hooks.append(control.on_arrival)
        core.schedules.sensing.subscribe(control.on_frame)
    return control
