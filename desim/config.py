"""Scenario configuration: TOML (or a bare .sumocfg) -> validated pydantic models.

Every error becomes one ConfigError line naming the field or file and what is allowed.
"""

import tomllib
from pathlib import Path
from typing import Literal
from xml.etree import ElementTree

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from desim.errors import ConfigError

SCENARIO_ROOT = Path(__file__).resolve().parents[1] / "scenarios"
DEFAULT_STEP_LENGTH_S = 0.1  # thesis 4.1: SUMO step 100 ms


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid")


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
    """Passed to SUMO as they are, after desim's own options."""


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


class ModelSpec(BaseModel):
    """A plug-in model chosen by name: `{ type = "nakagami", m_near = 1.5 }` (radio_models registry)."""

    model_config = ConfigDict(extra="allow")
    type: str

    @property
    def params(self) -> dict:
        return dict(self.model_extra or {})

    def build(self):
        """The model instance (radio_models.create)."""
        import radio_models

        return radio_models.create(self.type, **self.params)

    @model_validator(mode="after")
    def _known(self):
        try:
            self.build()
        except (ValueError, TypeError) as exc:
            raise ValueError(str(exc).splitlines()[0]) from None
        return self


class Zone(Section):
    """An area: a polygon (network metres), a rectangle, or a road interval on one edge."""

    polygon_m: list[tuple[float, float]] | None = Field(None, min_length=3)
    x_min_m: float = -float("inf")
    x_max_m: float = float("inf")
    y_min_m: float = -float("inf")
    y_max_m: float = float("inf")
    edge: str | None = None
    """Road interval: vehicles on this SUMO edge between from_m and to_m (lane position)."""
    from_m: float = 0.0
    to_m: float = float("inf")


class ChannelSection(Section):
    """One DSRC channel: radio settings and its propagation/reception models (REFERENCE.md)."""

    number: int = 178
    """US DSRC channel: 172..184 even (178 = control channel CCH, 5.890 GHz)."""
    rate_mbps: Literal[3, 4.5, 6, 9, 12, 18, 24, 27] = 6  # IEEE 802.11-2007 17: 10 MHz OFDM rates
    tx_power_dbm: float = Field(20.0, ge=-20.0, le=33.0)  # SAE J2945/1 f(CBP) <= 50 %: 20 dBm
    noise_figure_db: float = Field(5.0, ge=0.0, le=20.0)
    """Added to thermal noise (-104 dBm in 10 MHz); 5 dB is a typical receiver (unverified)."""
    cca_threshold_dbm: float = -85.0  # carrier sense at the minimum sensitivity (ASTM E2213-03: -85 dBm)
    pathloss: ModelSpec = ModelSpec(type="two_ray_interference")  # Sommer & Dressler 2011 (Veins default)
    shadowing: ModelSpec = ModelSpec(type="lognormal", sigma_db=3.0)  # 3GPP TR 37.885: 3 dB (LOS)
    fading: ModelSpec = ModelSpec(type="nakagami")  # m 1.5 below 80 m, 0.75 beyond (Veins)
    reception: ModelSpec = ModelSpec(type="sinr", sensitivity_dbm=-92.0)  # u-blox VERA-P1 at 6 Mb/s
    vehicle_blockage: bool = False
    """Add NLOSv loss (3GPP TR 37.885) for links whose line of sight crosses other vehicles."""
    candidate_range_m: float | None = Field(None, gt=0.0)
    """Receivers farther away are not evaluated (default: where the mean power falls 20 dB below
    sensitivity even with +3 sigma shadowing)."""
    queue_limit: int = Field(16, ge=1, le=10_000)
    """Frames waiting per device and channel; a frame beyond it is a queue_drop."""

    @model_validator(mode="after")
    def _channel(self):
        import radio_models

        if self.number not in (172, 174, 176, 178, 180, 182, 184):
            raise ValueError(f"number must be a US DSRC channel 172..184 (even), got {self.number}")
        for kind in ("pathloss", "shadowing", "fading", "reception"):
            spec = getattr(self, kind)
            if radio_models.kind_of(spec.type) != kind:
                allowed = ", ".join(radio_models.available(kind))
                raise ValueError(f"{kind}: {spec.type!r} is not a {kind} model; allowed: {allowed}")
        return self


class ServiceChannelSection(ChannelSection):
    number: int = 172
    """Service channel for superframes (172: 5.860 GHz, 47 CFR 90.377(b) safety of life)."""


class CellularSection(Section):
    """Cellular/cloud path: uplink -> cloud -> (cloud-cloud) -> downlink, each hop a latency model."""

    preset: Literal["thesis_table5", "none"] = "thesis_table5"
    """Latency models of the hops when not given below (thesis Table 5, reconstructed: see README)."""
    uplink: ModelSpec | None = None
    cloud: ModelSpec | None = None
    cloud_to_cloud: ModelSpec | None = None
    downlink: ModelSpec | None = None
    host: ModelSpec | None = None
    """OBU -> host (ROS) hand-over, added to every DSRC delivery (thesis Table 5: DSRC OBU - ROS)."""
    two_clouds: bool = False
    """Sender and receivers on different clouds: every message crosses the cloud-to-cloud hop."""
    loss_probability: float = Field(0.0, ge=0.0, le=1.0)
    """Independent loss probability of each of uplink and downlink."""
    uplink_bps: float = Field(10e6, gt=0.0)
    downlink_bps: float = Field(20e6, gt=0.0)
    """Throughputs that turn message bytes into serialization delay."""
    relevance_radius_m: float = Field(300.0, gt=0.0)
    """The cloud forwards a message to the vehicles within this radius of its sender (geocast)."""
    coverage_holes: list[Zone] = []


class RsuSection(Section):
    """A roadside unit: a static DSRC device (both channels) at x_m, y_m."""

    x_m: float
    y_m: float
    tx_power_dbm: float = Field(23.0, ge=-20.0, le=33.0)  # 47 CFR 90.377: EIRP <= 33 dBm on 172/178
    rebroadcast: bool = True
    """RSU -> OBU: rebroadcast on DSRC, once, every message it receives (store and forward)."""
    to_cloud: bool = False
    """RSU backhaul: forward every message it receives to the cloud, which sends it down to the
    vehicles within cellular.relevance_radius_m of the RSU."""
    relay_latency: ModelSpec | None = None
    """Delay before a rebroadcast (default: thesis Table 5 DSRC RSU - OBU, reconstructed)."""
    backhaul_latency: ModelSpec = ModelSpec(type="constant", latency_s=0.005)
    """RSU -> cloud over the wired backhaul (5 ms: an assumption, unverified)."""


Policy = Literal["dsrc", "cellular", "both", "split"]


class RouterSection(Section):
    """Split-level router (thesis 6.1): which path each message class takes."""

    bsm: Policy = "dsrc"
    superframe: Policy = "dsrc"
    split_low_res_objects: int = Field(8, ge=0, le=255)
    """With policy "split": objects in the low-resolution DSRC copy (the nearest to the sender)."""
    dead_zone_fallback: bool = True
    """A sender inside a DSRC dead zone sends over cellular instead (thesis 6: redundancy)."""
    dsrc_dead_zones: list[Zone] = []


class RadioSection(Section):
    enabled: bool = True
    cch: ChannelSection = ChannelSection()
    sch: ServiceChannelSection = ServiceChannelSection()

    @field_validator("sch", mode="before")
    @classmethod
    def _any_channel_section(cls, value):
        """Accept a plain ChannelSection for the service channel (e.g. built in code)."""
        return value.model_dump() if type(value) is ChannelSection else value

    access_av: Literal["continuous", "alternating"] = "continuous"
    """IEEE 1609.4 access of AVs: one radio per channel (continuous) or one alternating radio."""
    access_connected: Literal["continuous", "alternating"] = "continuous"
    access_rsu: Literal["continuous", "alternating"] = "continuous"
    bsm_ac: Literal["AC_VO", "AC_VI", "AC_BE", "AC_BK"] = "AC_VO"
    superframe_ac: Literal["AC_VO", "AC_VI", "AC_BE", "AC_BK"] = "AC_VI"
    security: Literal["none", "digest", "certificate"] = "digest"
    """IEEE 1609.2 overhead per frame: digest ~93 B (measured), certificate ~160 B (unverified)."""
    certificate_bytes: int = Field(160, ge=0, le=2000)
    congestion_control: bool = False
    """SAE J2945/1 rate (from density) and power (from channel busy percentage) control."""
    simulated_bsms: bool = False
    """Thesis 6.2.2: AVs also send BSMs for the non-connected vehicles they track (simulated BSMs)."""
    cellular: CellularSection = CellularSection()
    router: RouterSection = RouterSection()
    rsus: list[RsuSection] = []
    pdr_range_m: float = Field(300.0, gt=0.0)
    """pdr_cch / pdr_sch count the candidate receivers within this distance of the sender."""


class PerceptionSection(Section):
    """AV sensing (thesis 4.1): LIDAR -> noise -> segmentation -> EKF tracks -> superframes."""

    enabled: bool = True
    """Off: superframes carry oracle object lists (true vehicles within range, Gaussian error)."""
    beams: int = Field(720, ge=8, le=7200)  # thesis 4.1: 360 deg at 0.5 deg
    max_range_m: float = Field(120.0, gt=0.0, le=500.0)  # thesis 4.1: 120 m
    sigma_m: float = Field(0.03, gt=0.0, le=10.0)
    """Range noise of a good sensor (typical automotive LIDAR accuracy, unverified)."""
    bad_variance_factor: float = Field(4.0, ge=1.0, le=1e4)  # thesis 4.2: bad sensors 4x the variance
    angle_sigma_rad: float = Field(1e-4, ge=0.0, le=0.1)  # thesis 4.1: very low angle noise
    beam_dropout: float = Field(0.0, ge=0.0, le=1.0)
    bad_beam_dropout: float = Field(0.01, ge=0.0, le=1.0)
    bad_object_miss: float = Field(0.05, ge=0.0, le=1.0)
    """Probability that a bad sensor misses a whole vehicle in a frame (unverified)."""
    bsm_labels: bool = False
    """Thesis 4.1: received BSMs label the tracks of connected vehicles and correct their velocity
    (desim.perception.pipeline). Off by default: every received BSM must then be decoded (~5 % of a
    lane-change setting-1 run) and on settings 1 it changed ghosts by -1..+2 and passes by 0..1."""


class FusionSection(Section):
    """Cooperative fusion at each AV's superframe time (thesis 3.2.3-3.2.4) and its grading."""

    enabled: bool = True
    """Off: the baseline without sharing: FN events are still graded, nothing corrects them."""
    metric: Literal["distance", "angle"] = "distance"  # thesis 5 associates by angle; both offered
    test: Literal["mdt", "ks", "kl", "kl_sym"] = "mdt"  # thesis 3.2.4: MDT; KS and KL discussed
    tolerance: float = Field(0.05, gt=0.0, lt=1.0)  # thesis 3.2.4 example: 5 %
    threshold: float = Field(95.0, ge=0.0, le=100.0)  # thesis 3.2.4 example: 95
    window_s: float = Field(1.5, gt=0.0, le=10.0)
    """Received superframes younger than this take part (superframes come every 1 s, thesis 4.1)."""
    q_m2ps3: float = Field(0.4, gt=0.0)
    """Process noise for predicting received objects to now (the tracker's, desim.perception.ekf)."""
    health_weighted: bool = False
    """Thesis 7 (future work): weight each contributor's precision by its sensor health, the share of
    its own evaluations whose test did not diverge (floor 0.1); the weight would travel with its
    superframe (not encoded yet: desim reads the sender's own running record)."""
    combinatorial: bool = False
    """Thesis 7 (future work): judge case c on the subset of contributors that agrees best with the local
    reading (desim.fusion.decisions.decide_combinatorial, at most 4 per object: 15 subsets), so a
    majority of bad contributors cannot pull the fused estimate off; the map is fused from that subset."""
    self_gate_m: float = Field(2.5, ge=0.0, le=50.0)
    """A received object sent within this distance of the receiver's own box at the superframe's time is
    the receiver itself and is dropped (it knows its poses, thesis 4.1.2); default: the association gate
    (desim.fusion.association)."""
    evaluation_delay_s: float = Field(0.1, ge=0.0, lt=1.0)
    """An AV evaluates this long after its superframe instant (default: one LIDAR frame later, after
    that frame's SUMO step and tracking), so the superframes sent at that instant (on the air and at
    the host within a few ms) take part fresh, and truth and local map are of the same instant."""


class TruthSection(Section):
    """Ground truth from SUMO beyond collisions: its SSM device for conflicts (time to collision)."""

    ssm: bool = True
    ttc_threshold_s: float = Field(3.0, gt=0.0, le=30.0)  # SUMO SSM device default TTC threshold: 3.0 s


class OutputSection(Section):
    trace: bool = False
    """Record every kernel event in a `trace` table."""
    positions: bool = True
    """Record every vehicle's pose once per second, at the fusion evaluation instants (`positions`)."""


class ControlSection(Section):
    """AVs drive on their perceived world (desim.control): IDM following, MOBIL-safe lane changes, yields."""

    enabled: bool = True
    """On: AVs follow their own perception (SUMO's safety checks off for them, so a missed vehicle can be
    hit). Off: AVs stay under SUMO's models like every other vehicle. Needs perception.enabled."""
    takeover_delay_s: float = Field(0.3, ge=0.0, le=60.0)
    """SUMO drives an AV this long after departure: tracks are confirmed after 3 hits (0.3 s at 10 Hz)."""
    accel_mps2: float | None = Field(None, gt=0.0, le=20.0)
    """IDM maximum acceleration a; unset: the vehicle type's accel (SUMO vType)."""
    decel_mps2: float | None = Field(None, gt=0.0, le=20.0)
    """IDM comfortable deceleration b; unset: the vehicle type's decel."""
    time_headway_s: float | None = Field(None, gt=0.0, le=10.0)
    """IDM desired time headway T; unset: the vehicle type's tau."""
    min_gap_m: float | None = Field(None, ge=0.0, le=50.0)
    """IDM jam distance s0; unset: the vehicle type's minGap."""
    idm_delta: float = Field(4.0, gt=0.0, le=20.0)  # Treiber, Hennecke & Helbing 2000: delta = 4
    safe_decel_mps2: float = Field(4.0, gt=0.0, le=20.0)  # MOBIL b_safe (Kesting et al. 2007): 4 m/s^2
    object_margin_m: float = Field(1.0, ge=0.0, le=10.0)
    """Added beyond a perceived point when measuring gaps: a LIDAR centroid lies on the visible face of a
    vehicle, not at its end (assumption; half a passenger car's length is 2.5 m)."""
    side_margin_m: float = Field(6.0, ge=0.0, le=20.0)
    """The same for objects in the lane beside, whose flank the LIDAR sees: half the longest vehicle type
    (a 12 m bus, scenarios/vtypes.add.xml), as a perceived object carries no length."""
    lane_change_threshold_mps2: float = Field(0.1, ge=0.0, le=10.0)  # MOBIL Delta a_th (Kesting et al. 2007)
    keep_right_bias_mps2: float = Field(0.3, ge=0.0, le=10.0)  # MOBIL Delta a_bias, keep right (ibid.)
    lane_change_hold_s: float = Field(1.0, gt=0.0, le=30.0)
    """After a lane change request no new lateral decision for this long (changeLane duration; assumption)."""
    yield_radius_m: float = Field(120.0, gt=0.0, le=1000.0)  # thesis 4.1: the LIDAR range, 120 m
    """At a stop-controlled junction, perceived objects within this distance of its centre are considered."""
    yield_window_s: float = Field(6.5, ge=0.0, le=60.0)
    """Yield to an object that reaches the junction area within this time (HCM 2000 Exh. 17-5: base critical
    headway of a minor-street through movement, 6.5 s)."""
    approach_speed_mps: float = Field(0.5, ge=0.0, le=10.0)
    """An object approaches the junction if it closes in faster than this (below: standing; assumption)."""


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


STUDIES = "studies"
"""scenarios/studies/ holds sweep and latency-budget files, not scenarios."""


def builtin_scenarios() -> list[str]:
    """Names like 'lane_change/setting1' of the scenario files shipped in scenarios/."""
    return sorted(
        str(p.relative_to(SCENARIO_ROOT).with_suffix(""))
        for p in SCENARIO_ROOT.glob("*/*.toml")
        if p.parent.name != STUDIES
    )


def resolve_scenario_path(scenario: str) -> Path:
    """A scenario argument -> an existing file: a path, or a built-in name."""
    path = Path(scenario)
    if path.is_file():
        return path.resolve()
    builtin = SCENARIO_ROOT / f"{scenario}.toml"
    if builtin.is_file():
        return builtin
    if path.suffix in (".toml", ".sumocfg") or path.parent != Path("."):
        raise ConfigError(f"scenario: file not found: {scenario}")
    raise ConfigError(
        f"scenario: unknown scenario {scenario!r}; give a .toml or .sumocfg path or one of: "
        + ", ".join(builtin_scenarios())
    )


def sumocfg_step_length_s(sumocfg: Path) -> float | None:
    """The <step-length value=...> of a SUMO configuration, if it sets one."""
    try:
        root = ElementTree.parse(sumocfg).getroot()
    except (ElementTree.ParseError, OSError) as exc:
        raise ConfigError(f"{sumocfg}: not a readable SUMO configuration ({exc})") from None
    node = root.find(".//step-length")
    if node is None or node.get("value") is None:
        return None
    try:
        return float(node.get("value"))
    except ValueError:
        raise ConfigError(f"{sumocfg}: step-length must be a number (got {node.get('value')!r})") from None


def parse_override(text: str) -> tuple[list[str], object]:
    """'a.b.c=value' -> (['a', 'b', 'c'], value); the value is read as TOML, else kept as a string."""
    key, sep, raw = text.partition("=")
    parts = key.strip().split(".")
    if not sep or not all(p.strip() for p in parts):
        raise ConfigError(f"--set {text!r}: expected dotted.key=value, e.g. roles.av_share=0.5")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return [p.strip() for p in parts], value


def apply_override(data: dict, parts: list[str], value: object) -> None:
    """Set data[parts[0]][parts[1]]... = value, creating tables on the way."""
    node = data
    for i, part in enumerate(parts[:-1]):
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(f"--set {'.'.join(parts)}: {'.'.join(parts[: i + 1])} is a value, not a table")
    node[parts[-1]] = value


def format_validation_error(exc: ValidationError, root: type[BaseModel], source: str) -> str:
    """One line for a pydantic error: the source, the field, what is wrong or allowed (typos first)."""
    errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
    first = errors[0]
    loc = first["loc"]
    field_name = (
        "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc).lstrip(".") or "(top level)"
    )
    if first["type"] == "extra_forbidden":
        model = model_at(root, loc[:-1])
        allowed = ", ".join(f.alias or n for n, f in model.model_fields.items()) if model else "none"
        message = f"unknown key; allowed here: {allowed}"
    elif first["type"] == "missing":
        message = "required key is missing"
    else:
        message = first["msg"].removeprefix("Value error, ")
        if "input" in first and first["type"] not in ("model_type", "dict_type", "value_error"):
            message += f" (got {first['input']!r})"
    more = f" (+{len(errors) - 1} more)" if len(errors) > 1 else ""
    return f"{source}: {field_name}: {message.splitlines()[0]}{more}"


def model_at(root: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The pydantic model at a location (field names or aliases; list indices skipped), if any."""
    model: type[BaseModel] | None = root
    for part in loc:
        if isinstance(part, int):
            continue
        fields = {f.alias or n: f for n, f in model.model_fields.items()}
        if part not in fields:
            return None
        annotation = fields[part].annotation
        args = getattr(annotation, "__args__", (annotation,))
        model = next((a for a in args if isinstance(a, type) and issubclass(a, BaseModel)), None)
        if model is None:
            return None
    return model


def read_toml(path: Path) -> dict:
    """A TOML file's table; a syntax or read error is a one-line ConfigError naming the file."""
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: TOML syntax error: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read ({exc})") from None


def load_scenario(scenario: str, overrides: list[str] = ()) -> tuple[ScenarioConfig, list[str]]:
    """Load and validate a scenario; returns the config and notes for the user (e.g. step length)."""
    path = resolve_scenario_path(scenario)
    notes: list[str] = []
    if path.suffix == ".sumocfg":
        data: dict = {"scenario": {"name": path.stem, "sumo_config": str(path)}}
        base = path.parent
    else:
        data = read_toml(path)
        base = path.parent
    for text in overrides:
        apply_override(data, *parse_override(text))
    try:
        config = ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, ScenarioConfig, str(path))) from None
    sumocfg = config.scenario.sumo_config
    if not sumocfg.is_absolute():
        sumocfg = (base / sumocfg).resolve()
    if not sumocfg.is_file():
        raise ConfigError(f"scenario.sumo_config: file not found: {sumocfg}")
    config.scenario.sumo_config = sumocfg
    notes += _reconcile_step_length(config, data, path)
    return config, notes


def _reconcile_step_length(config: ScenarioConfig, data: dict, path: Path) -> list[str]:
    """Choose the step length when the scenario and its .sumocfg disagree, and say which one."""
    cfg_step_s = sumocfg_step_length_s(config.scenario.sumo_config)
    chosen_by_user = "step_length_s" in data.get("simulation", {})
    if cfg_step_s is None or abs(cfg_step_s - config.simulation.step_length_s) < 1e-12:
        return []
    if chosen_by_user:
        return [
            f"step length: {config.simulation.step_length_s:g} s from {path.name} "
            f"(the SUMO configuration says {cfg_step_s:g} s)"
        ]
    config.simulation.step_length_s = cfg_step_s
    return [
        f"step length: {cfg_step_s:g} s from {config.scenario.sumo_config.name} "
        f"(desim's default is {DEFAULT_STEP_LENGTH_S:g} s; override with --set simulation.step_length_s=...)"
    ]
