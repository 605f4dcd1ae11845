"""What is simulated: scenario, SUMO, demand, roles, schedules, truth and output; ScenarioConfig, the root."""

from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator, model_validator

from desim.config.apps import ApplicationSpec
from desim.config.av import ControlSection, FusionSection, PerceptionSection
from desim.config.radio import RadioSection
from desim.config.section import Section
from desim.sumo import extra_args

DEFAULT_STEP_LENGTH_S = 0.1  # thesis 4.1: SUMO step 100 ms


class ScenarioSection(Section):
    name: str = Field(min_length=1)
    sumo_config: Path
    """SUMO configuration (.sumocfg); a relative path is relative to the scenario file."""


class SimulationSection(Section):
    step_length_s: float = Field(DEFAULT_STEP_LENGTH_S, gt=0.0, le=10.0)
    duration_s: float = Field(3600.0, gt=0.0, le=10 * 86400.0)
    """Upper bound; a run also ends when every vehicle has left."""
    seed: int = Field(1, ge=0, lt=2**32)


class SumoSection(Section):
    collision_action: Literal["remove", "warn", "teleport", "none"] = "remove"
    """SUMO --collision.action; 'remove' takes both vehicles out, like a crash."""
    check_junctions: bool = True
    """SUMO --collision.check-junctions: collisions inside junctions count too."""
    extra_args: list[str] = []
    """Passed to SUMO after desim's own options; outputs they name go into the run's sumo/ folder and
    GUI-only options are dropped (desim.sumo.extra_args). Options desim sets are refused."""

    @field_validator("extra_args")
    @classmethod
    def _passable(cls, args: list[str]) -> list[str]:
        reason = extra_args.refused(args)
        if reason:
            raise ValueError(reason)
        return args


class DemandSection(Section):
    """Random traffic generated per run: routes, types and departures from the run seed (thesis 5)."""

    vehicles: int = Field(gt=0, le=100_000)
    depart_window_s: float = Field(gt=0.0)
    """Departure times are uniform in [0, depart_window_s)."""
    entries: list[str] = Field(min_length=1)
    exits: list[str] = Field(min_length=1)
    vtypes: dict[str, float] = Field(min_length=1)
    """vType id (defined in the scenario's SUMO files) -> relative weight."""
    depart_speed: str = "max"
    depart_lane: str = "best"

    @model_validator(mode="after")
    def _positive_weights(self):
        bad = [k for k, w in self.vtypes.items() if not w > 0]
        if bad:
            raise ValueError(f"vtypes weights must be > 0 (got {bad[0]} = {self.vtypes[bad[0]]})")
        return self


class TrafficSection(Section):
    stop_runner_share: float = Field(0.0, ge=0.0, le=1.0)
    """Share of vehicles that ignore right of way and run stop signs (thesis 4.2.2), drawn at departure."""


class RolesSection(Section):
    av_share: float = Field(0.0, ge=0.0, le=1.0)
    connected_share: float = Field(0.0, ge=0.0, le=1.0)
    """Share of all vehicles that are connected but not autonomous."""
    bad_sensor_share: float = Field(0.0, ge=0.0, le=1.0)
    """Share of AVs whose sensor is bad (thesis 4.2: variance 4x)."""
    assignment: Literal["quota", "bernoulli"] = "bernoulli"

    @model_validator(mode="after")
    def _shares_sum(self):
        if self.av_share + self.connected_share > 1.0 + 1e-12:
            raise ValueError(
                f"av_share + connected_share must be <= 1 (got {self.av_share + self.connected_share:g})"
            )
        return self


class SchedulesSection(Section):
    sensing_hz: float = Field(10.0, gt=0.0, le=1000.0)  # thesis 4.1: sensors at 10 Hz
    bsm_hz: float = Field(10.0, gt=0.0, le=100.0)  # SAE J2945/1: BSM every 100 ms
    superframe_hz: float = Field(1.0, gt=0.0, le=100.0)  # thesis 4.1: every 10 steps
    bsm_phase: Literal["random", "aligned"] = "random"
    superframe_phase: Literal["random", "aligned"] = "random"
    """random: each AV sends its superframes at its own phase of the period (AVs' clocks are not
    synchronized; design choice); aligned: all at the period boundary, where under the EDCA MAC they all
    find the medium idle and start in the same slot."""
    phase_resolution_s: float = Field(1e-6, ge=1e-6, le=0.1)
    """Grid of the random phases: 1 us, as continuous as the kernel's clock (vehicles sharing a phase start
    in the same EDCA slot and collide, where real generation times differ); coarser grids wake a
    schedule fewer times per period."""


class TruthSection(Section):
    """Ground truth from SUMO beyond collisions: conflicts (time to collision below a threshold)."""

    conflicts: Literal["ttc", "ssm", "none"] = "ttc"
    """Who finds them: "ttc" desim from SUMO's leaders and junction foes at every step (desim.truth.ttc:
    memory bounded by the open conflicts), "ssm" SUMO's SSM device (every encounter's trajectory kept
    while the two stay within 50 m: in dense traffic memory and CPU grow with trip length), "none"."""
    ttc_threshold_s: float = Field(3.0, gt=0.0, le=30.0)  # SUMO SSM device default TTC threshold: 3.0 s


class OutputSection(Section):
    trace: bool = False
    """Record every kernel event in a `trace` table."""
    positions: bool = True
    """Record every vehicle's pose once per second, at the fusion evaluation instants (`positions`)."""
    receptions: Literal["all", "sample", "none"] = "sample"
    """Per-receiver rows of `messages` (event "rx") and `latency` (hops with a receiver): "all" of them,
    those of a "sample" of transmissions (1 in receptions_sample_one_in, chosen by a hash of msg_id:
    desim.net.record_level), or "none". Transmission rows, the online aggregates (reception_counts,
    latency_histograms) and summary.json are the same at every level."""
    positions_hz: float = Field(1.0, gt=0.0, le=100.0)
    """Rate of the `positions` rows, Hz: 1 (our choice) gives the FN snapshot's instants; 10 (every step at
    the default step) gives `desim view` a smooth replay. Rows are at k / positions_hz +
    fusion.evaluation_delay_s, so every rate includes the 1 Hz instants when it is a whole number."""
    receptions_sample_one_in: int = Field(10, ge=1, le=1_000_000)
    """With receptions = "sample": keep the receptions of 1 transmission in this many (our choice: 10)."""


class ScenarioConfig(Section):
    scenario: ScenarioSection
    simulation: SimulationSection = SimulationSection()
    sumo: SumoSection = SumoSection()
    demand: DemandSection | None = None
    traffic: TrafficSection = TrafficSection()
    roles: RolesSection = RolesSection()
    schedules: SchedulesSection = SchedulesSection()
    radio: RadioSection = RadioSection()
    perception: PerceptionSection = PerceptionSection()
    fusion: FusionSection = FusionSection()
    truth: TruthSection = TruthSection()
    control: ControlSection = ControlSection()
    output: OutputSection = OutputSection()
    applications: list[ApplicationSpec] = []
    """User applications (desim.apps), hosted in this order."""

    @model_validator(mode="after")
    def _routes_given_once(self):
        """With [demand] desim passes the generated routes as --route-files: SUMO takes it only once."""
        if self.demand is not None and "route-files" in extra_args.option_names(self.sumo.extra_args):
            raise ValueError("sumo.extra_args: --route-files is set by desim when [demand] generates routes")
        return self

    @model_validator(mode="after")
    def _miss_episodes_fit_the_sensing_rate(self):
        """Loss episodes of bad sensors need per-frame probabilities <= 1 at the sensing period."""
        from desim.perception.miss_episodes import MissChain  # the one place the chain is derived

        p = self.perception
        MissChain.of(p.bad_miss_mean_s, p.bad_miss_share, 1.0 / self.schedules.sensing_hz)
        return self
