"""Sections of what an AV does on board: perception, cooperative fusion, control."""

from typing import Literal

from pydantic import Field, model_validator

from desim.config.section import Section


class PerceptionSection(Section):
    """AV sensing (thesis 4.1): LIDAR -> noise -> segmentation -> EKF tracks -> superframes."""

    enabled: bool = True
    """Off: superframes carry oracle object lists (true vehicles within range, Gaussian error)."""
    beams: int = Field(720, ge=8, le=7200)  # thesis 4.1: 360 deg at 0.5 deg
    max_range_m: float = Field(120.0, gt=0.0, le=500.0)  # thesis 4.1: 120 m
    sigma_m: float = Field(0.03, gt=0.0, le=10.0)
    """Range noise of a good sensor (typical automotive LIDAR accuracy, unverified)."""
    accel_sigma_mps2: float = Field(2.0, gt=0.0, le=20.0)
    """Acceleration spread of the tracked vehicles (typical of urban cars, unverified; not in the thesis):
    the tracker's process noise is q = accel_sigma^2 x the sensing period (desim.perception.ekf), and
    fusion predicts received objects with the same q."""
    manoeuvre_accel_sigma_mps2: float = Field(3.4, gt=0.0, le=30.0)
    """Acceleration spread of a track while it manoeuvres (desim.perception.tracking: noise level switching
    on the innovations): 0.75 a_max, the middle of the 0.5-1 a_max guideline for a piecewise-constant
    acceleration model (Bar-Shalom, Li & Kirubarajan 2001, 6.3.2, from memory), a_max the built-in
    passenger cars' braking decel (4.5 m/s^2, SUMO's vClass default, scenarios/vtypes.add.xml). Equal to
    accel_sigma_mps2: one noise level."""
    oracle_sigma_m: float = Field(0.3, gt=0.0, le=10.0)
    """With perception off: position sigma of the oracle's objects (a bad sensor's: x sqrt of
    bad_variance_factor) (design choice, unverified)."""
    bad_variance_factor: float = Field(4.0, ge=1.0, le=1e4)  # thesis 4.2: bad sensors 4x the variance
    angle_sigma_rad: float = Field(1e-4, ge=0.0, le=0.1)
    """Beam angle sigma, ~0.006 deg: "very low angle noise" (thesis 4.1; value unverified)."""
    beam_dropout: float = Field(0.0, ge=0.0, le=1.0)
    """Probability that a regular sensor loses a beam: thesis 4.1 models range noise only."""
    bad_beam_dropout: float = Field(0.01, ge=0.0, le=1.0)
    """Probability that a bad sensor loses a beam (unverified)."""
    bad_miss_mean_s: float = Field(2.0, gt=0.0, le=600.0)
    """Mean duration of an episode in which a bad sensor loses a vehicle (desim.perception.miss_episodes).
    Design choice (no measured duration found): 4x the tracker's deletion after 5 misses (0.5 s at 10 Hz),
    so 81 % of episodes (0.95^4) delete the track, as a persistent failure would; the sensing period turns it
    into per-frame probabilities, so any sensing rate keeps the durations."""
    bad_miss_share: float = Field(0.05, ge=0.0, le=1.0)
    """Steady-state share of frames in which a bad sensor has lost a given vehicle. Design choice: the
    per-frame miss probability of the i.i.d. model this replaced (0.05), so only the time structure changed;
    0: bad sensors lose nothing, 1: a blind bad sensor (every vehicle always lost)."""
    bsm_labels: bool = False
    """Thesis 4.1: received BSMs label the tracks of connected vehicles and correct their velocity
    (desim.perception.pipeline). Off by default: every received BSM must then be decoded (~5 % of a
    lane-change setting-1 run's time), for little change in the graded outcomes."""

    @model_validator(mode="after")
    def _manoeuvre_level(self):
        if self.manoeuvre_accel_sigma_mps2 < self.accel_sigma_mps2:
            raise ValueError(
                f"manoeuvre_accel_sigma_mps2 ({self.manoeuvre_accel_sigma_mps2}) must be >= accel_sigma_mps2 "
                f"({self.accel_sigma_mps2}): the manoeuvre level raises the nominal noise"
            )
        return self


class FusionSection(Section):
    """Cooperative fusion at each AV's superframe time (thesis 3.2.3-3.2.4) and its grading."""

    enabled: bool = True
    """Off: the baseline without sharing: FN events are still graded, nothing corrects them."""
    metric: Literal["distance", "angle", "mahalanobis"] = "mahalanobis"  # thesis 3.2.3 kNN; 5: by angle
    """kNN by Mahalanobis distance under both covariances (chi-square 99 % gate; design choice: with honest
    centre estimates a fixed 2.5 m gate split one car into two objects, intersection setting 1 overestimate
    37 % -> 15 %), Euclidean distance (2.5 m gate) or bearing (thesis 5) (desim.fusion.association)."""
    test: Literal["mdt", "mdt_cdf", "ks", "kl", "kl_sym"] = "mdt"  # thesis 3.2.4: MDT; KS and KL discussed
    """mdt: the thesis's test on percentile values; mdt_cdf: a variant on CDF levels (desim.fusion.mdt)."""
    tolerance: float = Field(0.05, gt=0.0, lt=1.0)  # thesis 3.2.4 example: "5 percent (deviation)"
    """MDT: allowed |difference| of a percentile value relative to the fused one; mdt_cdf: in CDF units."""
    threshold: float = Field(95.0, ge=0.0, le=100.0)  # thesis 3.2.4 example: 95
    tolerance_sigmas: float = Field(0.0, ge=0.0, le=10.0)
    """mdt only, a variant (design choice, not the thesis's): the allowance is at least this many combined
    sigmas of the two readings; 0: the thesis's test; 2.5: honest readings converge at short range too
    (desim.fusion.mdt.max_deviation_test)."""
    window_s: float = Field(1.5, gt=0.0, le=10.0)
    """Received superframes younger than this take part (superframes come every 1 s, thesis 4.1)."""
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

    @model_validator(mode="after")
    def _sigma_floor_for_mdt(self):
        if self.tolerance_sigmas and self.test != "mdt":
            raise ValueError(f"tolerance_sigmas applies to test 'mdt' only; test is {self.test!r}")
        return self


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
