"""Radio sections: the DSRC channels, the cellular/cloud path, roadside units and the split-level router."""

from typing import Literal

from pydantic import Field, field_validator, model_validator

from desim.config.radio_presets import PRESETS, under
from desim.config.section import ModelSpec, Section, Zone


class ChannelSection(Section):
    """One DSRC channel: radio settings and its propagation/reception models (REFERENCE.md)."""

    number: int = 178
    """US DSRC channel: 172..184 even (178 = control channel CCH, 5.890 GHz)."""
    rate_mbps: Literal[3, 4.5, 6, 9, 12, 18, 24, 27] = 6  # IEEE 802.11-2007 17: 10 MHz OFDM rates
    tx_power_dbm: float = Field(20.0, ge=-20.0, le=33.0)  # SAE J2945/1 f(CBP) <= 50 %: 20 dBm
    noise_figure_db: float = Field(5.0, ge=0.0, le=20.0)
    """Added to thermal noise (-104 dBm in 10 MHz); 5 dB is a typical receiver (unverified)."""
    cca_threshold_dbm: float = -85.0  # carrier sense at the minimum sensitivity (ASTM E2213-03: -85 dBm)
    """Preamble-detect CCA: busy while a frame this strong is on the air at the device."""
    cca_ed_threshold_dbm: float = -65.0  # 802.11-2016 17.3.10.6: 20 dB above -85 (ns-3.37 CcaEdThreshold -62)
    """Energy-detect CCA (edca MAC): busy while the sum of every frame's power at the device reaches it."""
    mac: Literal["legacy", "edca"] = "edca"  # IEEE 802.11-2016 10.22.2 (validated: README "Radio")
    """edca: desim.net.edca (slotted, 802.11-2016); legacy: desim.net.mac (deferral to sensed frame ends,
    no same-slot collisions)."""
    contention: Literal["edca", "dcf"] = "edca"  # 802.11-2016 10.22.2: EDCA per access category
    """edca MAC: AIFS/CW per access category, or dcf: AIFSN 2, CWmin 15 for all (ns-3.37 OcbWifiMac)."""
    pathloss: ModelSpec = ModelSpec(type="two_ray_interference")  # Sommer & Dressler 2011 (Veins default)
    shadowing: ModelSpec = ModelSpec(type="lognormal", sigma_db=3.0)  # 3GPP TR 37.885: 3 dB (LOS)
    fading: ModelSpec = ModelSpec(type="nakagami")  # m 1.5 below 80 m, 0.75 beyond (Veins)
    reception: ModelSpec = ModelSpec(type="ns3_table", detect_dbm=-92.0)  # ns-3.37 default; u-blox VERA-P1
    """Error rate of ns-3.37's default model (TableBasedErrorRateModel), preamble detected from -92 dBm
    (u-blox VERA-P1 sensitivity at 6 Mb/s) and 4 dB SNR; "nist" (Veins's) and the step "sinr" also."""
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
        if self.mac == "legacy" and self.contention != "edca":
            raise ValueError(f"contention={self.contention!r} needs mac='edca' (the legacy MAC is EDCA only)")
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
    preset: Literal["none", "ns3_wave"] = "none"
    """Channel settings under the scenario's own (desim.config.radio_presets): ns3_wave mirrors ns-3.37."""
    cch: ChannelSection = ChannelSection()
    sch: ServiceChannelSection = ServiceChannelSection()

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data):
        """Both channels' settings start from the preset's, then the scenario's keys apply."""
        if not isinstance(data, dict) or data.get("preset", "none") not in PRESETS:
            return data  # not a preset name: the field's own check says what is allowed
        preset = PRESETS[data.get("preset", "none")]
        if not preset:
            return data
        out = dict(data)
        for channel in ("cch", "sch"):
            given = out.get(channel, {})
            if isinstance(given, dict):
                out[channel] = under(preset, given)
        return out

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
