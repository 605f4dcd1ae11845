"""Multi-target tracking per AV on the batched EKF: one table holds every track of every AV.

A step predicts all tracks to the same instant, gates each measurement against the tracks of
the AV that made it (squared Mahalanobis distance of the innovation, chi-square 2 dof at 99 %),
assigns greedily nearest first (one measurement per track), updates the assigned tracks in one
EKF batch, deletes stale tracks and births a track from each unassigned measurement, except one
close to a track that missed this scan: that is most likely the track's own target just outside
the gate (1 % of scans), and a birth there would duplicate the track. The thesis
(3.2.2, 4.1) runs an EKF per obstacle but gives no association, confirmation or deletion rule;
those below are design choices. Confirmed tracks feed the superframe (thesis 4.1) as Gaussians.

Manoeuvres (a car braking for a junction at 4.5 m/s^2, turning) break the constant-velocity model's
nominal noise: measured at the intersection (setting 1, 300 s), the velocity's 95 % ellipse held the
truth for 40-53 % of the sent tracks of vehicles accelerating by more than 1.5 m/s^2 (99 % below 0.5
m/s^2), so receivers predicting them a second on put them metres off and took them for other objects.
A track therefore switches to a manoeuvre noise level while its innovations grow (Bar-Shalom, Li &
Kirubarajan 2001, 11.2: noise level switching on a fading-memory average of the normalised innovation
squared, NIS). The recent average (memory 0.8, about five scans) over its mean is approximately a
chi-square with 2 (1 + 0.8) / (1 - 0.8) = 18 degrees of freedom over 18; it is compared with the track's
own steady level (memory 0.98, about 50 scans) rather than with the NIS's nominal mean of 2, because a
cluster's covariance holds where on the car its centroid may lie, which persists from scan to scan:
steady tracks show NIS averages of 0.07-0.23 (median) in real runs, so the textbook thresholds never
fire. Up when the recent average exceeds its 95 % quantile (1.60 times the steady level), back when it
falls below the steady level. With honest noise (unit test) 4.5 % of steady scans switch up, as a 5 %
test should.
"""

from typing import NamedTuple

import numpy as np
from scipy.special import gammaincinv

from desim.perception import centre, ekf, ekf_core

GATE_CHI2 = 9.21  # chi-square 2 dof, 99 % quantile (scipy.stats.chi2.ppf(0.99, 2) = 9.2103)
NO_BIRTH_CHI2 = 18.42  # design choice: chi-square 2 dof, 99.99 % (-2 ln 1e-4) around a missed track
CONFIRM_HITS = 3  # design choice (thesis silent): birth plus two associated measurements
DELETE_MISSES = 5  # design choice (thesis silent): 0.5 s unseen at the 10 Hz sensor rate (thesis 4.1)
MAX_POS_TRACE_M2 = 2 * 5.0**2  # design choice: position std beyond ~5 m per axis (a car length) is lost
DEFAULT_BEAM_STEP_RAD = 2 * np.pi / 720  # thesis 4.1: 360 deg at 0.5 deg (the configured default)
V_MAX_MPS = 35.76  # scenarios/vtypes.add.xml: maxSpeed of every vehicle type (80 mph)
SIGMA_V_BIRTH_MPS = V_MAX_MPS / 2  # design choice: a newborn's velocity is 0 with the top speed at 2 sigma
NIS_MEMORY = 0.8  # design choice: the recent NIS average, about 1 / (1 - 0.8) = 5 scans
NIS_BASELINE_MEMORY = 0.98  # design choice: the track's steady NIS level, about 50 scans
_NIS_DOF = 2 * (1 + NIS_MEMORY) / (1 - NIS_MEMORY)  # 18: chi-square approximation of the recent average
# 1.60: its 95 % quantile over its mean (chi-square quantile 2 P^-1(dof / 2, 0.95))
MANOEUVRE_ENTER_RATIO = float(2 * gammaincinv(_NIS_DOF / 2, 0.95) / _NIS_DOF)


class Measurements(NamedTuple):
    """k detections of this step as flat arrays; bearing in the world frame (ekf module docstring)."""

    owner: np.ndarray  # (k,) index of the AV that measured
    range_m: np.ndarray  # (k,)
    bearing_rad: np.ndarray  # (k,)
    R: np.ndarray  # (k,2,2) covariance of [range_m, bearing_rad]
    sensor_xy_m: np.ndarray  # (k,2) sensor position in the world frame
    span_m: np.ndarray | None = None  # (k,) cluster extent across the line of sight; None: point targets


class Gaussians(NamedTuple):
    """Confirmed tracks of one AV as superframe objects (desim.messages.Superframe fields): estimates of
    the vehicles' centres (desim.perception.centre)."""

    xy_m: np.ndarray  # (n,2)
    cov_m2: np.ndarray  # (n,2,2)
    vel_mps: np.ndarray  # (n,2)
    track_ids: np.ndarray  # (n,)
    age_s: np.ndarray  # (n,) time since the last measurement
    vel_cov_m2ps2: np.ndarray  # (n,2,2) the velocity's covariance
    pos_vel_cov_m2ps: np.ndarray  # (n,2,2) centre-velocity: the centroid's (the offset is independent)


def same_owner_pairs(track_owner: np.ndarray, meas_owner: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All (track, measurement) index pairs with equal owner, from tracks sorted by owner and np.repeat."""
    order = track_owner.argsort(kind="stable")
    owner_sorted = track_owner[order]
    start = owner_sorted.searchsorted(meas_owner, side="left")
    count = owner_sorted.searchsorted(meas_owner, side="right") - start
    meas = np.arange(len(meas_owner)).repeat(count)
    within = np.arange(len(meas)) - (count.cumsum() - count).repeat(count)
    return order[start.repeat(count) + within], meas


def _distinct(a: np.ndarray) -> bool:
    """Whether no value occurs twice in a (cheaper than np.unique on the few pairs of a step)."""
    a = np.sort(a)
    return not (a[1:] == a[:-1]).any()


def greedy_assign(track: np.ndarray, meas: np.ndarray, cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-to-one pairs, cheapest first; vectorised in rounds whose winners a sequential greedy takes too."""
    if len(cost) < 2:
        return track, meas  # nothing to order or contend for
    order = np.argsort(cost, kind="stable")
    track, meas = track[order], meas[order]
    if _distinct(track) and _distinct(meas):
        return track, meas  # no contention: every pair wins (the usual case)
    won_t, won_m = [], []
    while len(track):
        first_t, first_m = np.zeros(len(track), bool), np.zeros(len(track), bool)
        first_t[np.unique(track, return_index=True)[1]] = True
        first_m[np.unique(meas, return_index=True)[1]] = True
        win = first_t & first_m  # the cheapest remaining pair of both its track and its measurement
        won_t.append(track[win])
        won_m.append(meas[win])
        free = ~(np.isin(track, track[win]) | np.isin(meas, meas[win]))
        track, meas = track[free], meas[free]
    return np.concatenate([np.zeros(0, int), *won_t]), np.concatenate([np.zeros(0, int), *won_m])


_COLUMNS = (
    "owner",
    "track_id",
    "x",
    "P",
    "hits",
    "misses",
    "age_s",
    "label",
    "span_m",
    "range_m",
    "size_m",
    "offsets",
    "heading_rad",
    "heading_sigma_rad",
    "los_rad",
    "nis_recent",
    "nis_baseline",
    "manoeuvre",
)  # TrackTable's per-track arrays


class TrackTable:
    """Every track of every AV as arrays, advanced by one vectorised step per sensor scan."""

    def __init__(
        self,
        q_m2ps3: float,
        beam_step_rad: float = DEFAULT_BEAM_STEP_RAD,
        manoeuvre_q_m2ps3: float | None = None,
    ):
        """`q_m2ps3`: process noise (ekf.process_noise_q_m2ps3 of the sensing period); `beam_step_rad`: the
        LIDAR's angle between beams (how well a cluster's span is known, desim.perception.centre);
        `manoeuvre_q_m2ps3`: the noise of a manoeuvring track (module docstring), None: one level."""
        self.q_m2ps3, self.beam_step_rad = q_m2ps3, beam_step_rad
        self.manoeuvre_q_m2ps3 = q_m2ps3 if manoeuvre_q_m2ps3 is None else manoeuvre_q_m2ps3
        self.t_s: float | None = None  # instant all tracks are predicted to
        self.owner = np.zeros(0, int)  # AV index
        self.track_id = np.zeros(0, int)
        self.x = np.zeros((0, 4))  # [x_m, y_m, vx_mps, vy_mps], world frame
        self.P = np.zeros((0, 4, 4))
        self.hits = np.zeros(0, int)  # measurements associated, birth included
        self.misses = np.zeros(0, int)  # consecutive scans without one
        self.age_s = np.zeros(0)  # time since the last measurement
        self.label = np.zeros(0, np.int64)  # BSM TemporaryID of the connected vehicle tracked, -1 unknown
        self.span_m = np.zeros(0)  # span of the last measurement's cluster (NaN: a point target)
        self.los_rad = np.zeros(0)  # world-frame bearing of the last measurement (line of sight)
        self.range_m = np.zeros(0)  # range of the last measurement
        self.size_m = np.zeros((0, 2))  # length, width of the vehicle from its BSM once labelled, NaN unknown
        self.offsets = np.zeros((0, 4))  # where the last cluster puts the centre (centre.centre_offsets)
        self.heading_rad = np.zeros(
            0
        )  # the vehicle's heading, last read from a speed that shows it (NaN: not yet)
        self.heading_sigma_rad = np.zeros(0)
        self.nis_recent = np.zeros(0)  # fading-memory averages of the NIS (module docstring)
        self.nis_baseline = np.zeros(0)
        self.manoeuvre = np.zeros(0, bool)  # predicted with the manoeuvre noise level
        self._next_id = 0

    @property
    def is_confirmed(self) -> np.ndarray:
        """Confirmed once CONFIRM_HITS measurements were associated (hits never decrease)."""
        return self.hits >= CONFIRM_HITS

    def step(self, now_s: float, m: Measurements) -> None:
        """Predict to now_s, gate, assign and update, delete stale tracks, birth from the rest."""
        dt_s = 0.0 if self.t_s is None else now_s - self.t_s
        if dt_s < 0:
            raise ValueError(f"step at {now_s} s is before the table's time {self.t_s} s")
        self.t_s = now_s
        z = np.column_stack((m.range_m, m.bearing_rad))
        span_m = np.full(len(z), np.nan) if m.span_m is None else np.asarray(m.span_m, dtype=float)
        birth = np.ones(len(z), bool)
        if len(self.x):  # else every measurement births a track
            assigned, near_missed = self._advance(dt_s, z, m, span_m)
            birth[assigned] = birth[near_missed] = False
        self._birth(m.owner[birth], z[birth], m.R[birth], m.sensor_xy_m[birth], span_m[birth])

    def _advance(
        self, dt_s: float, z: np.ndarray, m: Measurements, span_m: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Predict, gate, assign, update, delete; the measurements assigned, and those near a missed track."""
        self.x, self.P = ekf.predict(self.x, self.P, dt_s, self._q(self.manoeuvre))
        self.age_s += dt_s
        pair_t, pair_m = same_owner_pairs(self.owner, m.owner)
        d2 = ekf_core.pair_d2(self.x, self.P, pair_t, z, m.R, m.sensor_xy_m, pair_m)  # NIS of every pair
        gated = d2 <= GATE_CHI2
        gated_t, gated_m, gated_d2 = pair_t[gated], pair_m[gated], d2[gated]
        track, meas = greedy_assign(gated_t, gated_m, gated_d2)
        if len(track):
            keys = gated_t * len(z) + gated_m  # each (track, measurement) pair once: the winners' NIS by key
            order = np.argsort(keys)
            nis = gated_d2[order[np.searchsorted(keys[order], track * len(z) + meas)]]
            self._detect_manoeuvres(track, nis)
            self.x[track], self.P[track] = ekf.update(
                self.x[track], self.P[track], z[meas], m.R[meas], m.sensor_xy_m[meas]
            )
            self.span_m[track], self.range_m[track], self.los_rad[track] = span_m[meas], *z[meas].T
            self._place_centres(track[self.hits[track] + 1 >= CONFIRM_HITS])  # only confirmed ones are read
        hit = np.zeros(len(self.x), bool)
        hit[track] = True
        self.hits += hit
        self.misses = np.where(hit, 0, self.misses + 1)
        self.age_s[hit] = 0.0
        pos_trace_m2 = self.P[:, 0, 0] + self.P[:, 1, 1]
        self._keep((self.misses < DELETE_MISSES) & (pos_trace_m2 <= MAX_POS_TRACE_M2))
        return meas, pair_m[~hit[pair_t] & (d2 <= NO_BIRTH_CHI2)]

    def confirmed(self, owner: int, at_s: float | None = None) -> Gaussians:
        """The confirmed tracks of AV `owner` as Gaussians of the vehicles' centres with velocity, id and
        age; predicted (and aged) from the table's time to `at_s` if that is later. The table itself
        keeps the centroids the LIDAR measures (control reads them as the visible faces)."""
        sel = (self.owner == owner) & self.is_confirmed
        x, P, age_s = self.x[sel], self.P[sel], self.age_s[sel]
        dt_s = 0.0 if at_s is None or self.t_s is None else at_s - self.t_s
        if dt_s > 0:
            x, P = ekf.predict(x, P, dt_s, self._q(self.manoeuvre[sel]))
            age_s = age_s + dt_s
        xy_m, cov_m2 = self.centres(sel, x, P)
        return Gaussians(xy_m, cov_m2, x[:, 2:], self.track_id[sel], age_s, P[:, 2:, 2:], P[:, :2, 2:])

    def centres(self, sel, x: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centre estimates (k, 2) and covariances of the tracks `sel` (a mask or rows) whose state is x, P
        (the table's, or predicted), placed where the last measurement put each centre."""
        return centre.centre_estimates(x[:, :2], P[:, :2, :2], self.los_rad[sel], self.offsets[sel])

    def _place_centres(self, rows: np.ndarray) -> None:
        """Place the centres of the tracks `rows` from their last measurement (desim.perception.centre:
        span, range, heading from the velocity once it shows one, size from a BSM)."""
        heading, sigma = centre.heading_from_velocity(self.x[rows, 2:4], self.P[rows, 2:4, 2:4])
        moving = np.isfinite(heading)  # a vehicle that slows down keeps the heading it had
        self.heading_rad[rows[moving]], self.heading_sigma_rad[rows[moving]] = heading[moving], sigma[moving]
        views = centre.Views(
            self.span_m[rows],
            self.range_m[rows],
            self.los_rad[rows],
            self.heading_rad[rows],
            self.heading_sigma_rad[rows],
            self.size_m[rows],
        )
        self.offsets[rows] = centre.centre_offsets(views, self.beam_step_rad)

    def _q(self, manoeuvre: np.ndarray) -> np.ndarray:
        """Process noise per track: the manoeuvre level where `manoeuvre`, else the nominal one."""
        return np.where(manoeuvre, self.manoeuvre_q_m2ps3, self.q_m2ps3)

    def _detect_manoeuvres(self, rows: np.ndarray, nis: np.ndarray) -> None:
        """Fold the NIS of the measurements assigned to the tracks `rows` (on the prior: their gating
        distances) into their averages and switch their noise level (module docstring). The n-th NIS of a
        track weighs at least 1 / n, so the first ones are plain means."""
        first = 1.0 / self.hits[rows]  # hits so far, birth included: this is NIS number `hits`
        for name, memory in (("nis_recent", NIS_MEMORY), ("nis_baseline", NIS_BASELINE_MEMORY)):
            weight = np.maximum(1.0 - memory, first)
            getattr(self, name)[rows] = (1.0 - weight) * getattr(self, name)[rows] + weight * nis
        recent, baseline = self.nis_recent[rows], self.nis_baseline[rows]
        self.manoeuvre[rows] = np.where(
            self.manoeuvre[rows], recent > baseline, recent > MANOEUVRE_ENTER_RATIO * baseline
        )

    def confirmed_rows(self, owner: int) -> np.ndarray:
        """Table rows of the confirmed tracks of AV `owner`, in the order `confirmed(owner)` gives them."""
        return np.flatnonzero((self.owner == owner) & self.is_confirmed)

    def correct_velocity(
        self, rows: np.ndarray, label: np.ndarray, v_mps: np.ndarray, R_v: np.ndarray, size_m: np.ndarray
    ) -> None:
        """Label tracks with the connected vehicle they follow, update them with its BSM velocity and keep
        its size (k, 2) length, width (NaN where the BSM has none)."""
        self.x[rows], self.P[rows] = ekf.update_velocity(self.x[rows], self.P[rows], v_mps, R_v)
        self.label[rows], self.size_m[rows] = label, size_m

    def _keep(self, keep: np.ndarray) -> None:
        """Drop the tracks where keep is False."""
        if keep.all():
            return
        for name in _COLUMNS:
            setattr(self, name, getattr(self, name)[keep])

    def _birth(
        self, owner: np.ndarray, z: np.ndarray, R: np.ndarray, sensor_xy_m: np.ndarray, span_m: np.ndarray
    ) -> None:
        """New tentative tracks at the measured points: position covariance J R J^T, velocity 0 +- sigma."""
        if not len(z):
            return
        n, r, c, s = len(z), z[:, 0], np.cos(z[:, 1]), np.sin(z[:, 1])
        J = np.stack((np.column_stack((c, -r * s)), np.column_stack((s, r * c))), axis=1)  # d(x, y)/d(r, b)
        P = np.zeros((n, 4, 4))
        P[:, :2, :2] = J @ R @ ekf.transposed(J)
        P[:, 2, 2] = P[:, 3, 3] = SIGMA_V_BIRTH_MPS**2
        x = np.column_stack((sensor_xy_m + r[:, None] * np.column_stack((c, s)), np.zeros((n, 2))))
        ids = self._next_id + np.arange(n)
        self._next_id += n
        new = (owner, ids, x, P, np.ones(n, int), np.zeros(n, int), np.zeros(n), np.full(n, -1, np.int64))
        new += (
            span_m,
            z[:, 0],
            np.full((n, 2), np.nan),
            np.zeros((n, 4)),
            np.full(n, np.nan),
            np.full(n, np.nan),
        )
        new += (z[:, 1], np.zeros(n), np.zeros(n), np.zeros(n, bool))
        for name, value in zip(_COLUMNS, new, strict=True):
            setattr(self, name, np.concatenate((getattr(self, name), value)))
