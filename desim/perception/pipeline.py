"""The perception of every AV, once per LIDAR frame (the `sensing` schedule, 10 Hz, thesis 4.1).

All AVs in one pass: scan (every vehicle an oriented box, occlusion, the AV's own box never
hit) -> noise (bad sensors: 4x the variance, dropouts, whole vehicles lost in episodes that persist across
frames, desim.perception.miss_episodes) -> segmentation
(sequential compatible nearest neighbour, thesis 3.2.1) -> one batched EKF step over every
track of every AV (thesis 3.2.2). `superframe(row, t_s)` gives an AV's confirmed tracks as the
superframe the radio layer sends (thesis 4.1: every 10 frames).

BSM labels (thesis 4.1: connected vehicles' BSMs let an AV "correct and associate particular clusters
with the corresponding connected vehicles"): `heard` keeps each AV's latest received BSM per
vehicle (simulated BSMs alike). At each superframe, every confirmed track lying within LABEL_GATE_M
of the box a fresh BSM reports (predicted to now at its speed; one track per BSM, nearest first) is
labelled with that vehicle's TemporaryID and updated with its BSM velocity (a Kalman update,
`ekf.update_velocity`). A LIDAR centroid gives position well but velocity poorly for new or
close-range tracks; the corrected velocity is what receivers predict superframe objects with.
The label is not sent: the superframe's ObjectType has no "connected" value (superframe_subset.asn).

The ground truth of each frame (which box each beam hit) goes to `frame_truth` (desim.truth.visibility);
perception keeps none.
"""

import numpy as np

from desim.config import PerceptionSection
from desim.geometry import box_distance_m, largest_sigma_m, wrap_rad
from desim.messages import Superframe
from desim.messages.heard_bsms import HeardBsms
from desim.perception import lidar, noise, segmentation
from desim.perception.ekf import process_noise_q_m2ps3
from desim.perception.miss_episodes import MissChain, MissEpisodes
from desim.perception.objects import superframe_of
from desim.perception.records import LidarFrame
from desim.perception.tracking import Measurements, TrackTable, greedy_assign
from desim.world import World

BSM_MAX_AGE_S = 0.3
"""Design choice: a BSM labels tracks for three BSM periods (10 Hz, SAE J2945/1), two lost in a row."""
LABEL_GATE_M = 1.0
"""Track to reported box: below the 1.4 m between 1.8 m wide cars in 3.2 m lanes (segmentation.Gates)."""
SEND_MAX_SIGMA_V_MPS = 2.0
"""Design choice: a track goes into the superframe once its velocity sigma (largest axis) is at most
2 m/s (a newborn's is 17.9 m/s). Receivers predict objects up to fusion.window_s (1.5 s) ahead with the
sent velocity and its covariance (superframe_subset.asn), so a less certain velocity stays honest there,
and braking vehicles' tracks, whose noise level rises (desim.perception.tracking), are shared: measured
on the thesis-scale intersection setting 1 (10 runs), 25 of 28 FN events passed, 22 with 1 m/s."""


class Perception:
    """Sensing handler of the `sensing` schedule; tracks kept for superframes, control and fusion."""

    def __init__(
        self,
        cfg: PerceptionSection,
        *,
        world: World,
        rng: np.random.Generator,
        period_s: float,
        q_m2ps3: float,
        frame_truth,
    ):
        """`rng`: the noise stream; `period_s`: the sensing period; `q_m2ps3`: the tracker's process noise
        (desim.perception.ekf); `frame_truth`: takes each frame's ground truth, put(LidarFrame)
        (desim.truth.visibility)."""
        self.cfg, self.world, self.rng, self.frame_truth = cfg, world, rng, frame_truth
        self.enabled = cfg.enabled
        self.noise = noise.LidarNoise.of(cfg)
        self.episodes = MissEpisodes(MissChain.of(cfg.bad_miss_mean_s, cfg.bad_miss_share, period_s))
        """Which vehicles each bad sensor has lost, carried across frames."""
        self.tracks = TrackTable(
            q_m2ps3,
            beam_step_rad=2 * np.pi / cfg.beams,
            manoeuvre_q_m2ps3=process_noise_q_m2ps3(period_s, cfg.manoeuvre_accel_sigma_mps2),
        )
        self.owner: dict[str, int] = {}
        """AV id -> its index in the track table."""
        self.heard = HeardBsms(lambda receiver: receiver in self.owner, simulated=True)
        """The BSMs each AV received (simulated ones alike), for BSM labels: subscribed when bsm_labels."""
        self.bsm_vel_sigma_mps = cfg.accel_sigma_mps2 * BSM_MAX_AGE_S
        """A BSM's velocity, up to BSM_MAX_AGE_S old, at the tracker's acceleration sigma (0.6 m/s)."""
        self.frames = 0
        self.measurements = 0
        self.labelled = 0
        self.sent = 0

    def _owners(self, ids: list[str]) -> np.ndarray:
        return np.array([self.owner.setdefault(v, len(self.owner)) for v in ids], dtype=int)

    def sense(self, now_s: float, rows: np.ndarray) -> None:
        """One LIDAR frame of every AV in `rows`, into the track table."""
        w, cfg = self.world, self.cfg
        centres = np.column_stack((w.x_m, w.y_m))
        origins, headings = centres[rows], w.heading_rad[rows]
        ranges, labels = lidar.scan(
            origins,
            headings,
            centres,
            w.heading_rad,
            w.length_m,
            w.width_m,
            beams=cfg.beams,
            max_range_m=cfg.max_range_m,
            self_index=rows,
            return_index=True,
        )
        bad = w.bad_sensor[rows]
        sensed_ids = [w.ids[r] for r in rows]
        lost = self.episodes.step(sensed_ids, bad, w.ids, self.rng)
        noisy, angle_offsets = noise.apply_noise(
            ranges, bad, self.rng, self.noise, hit_labels=labels, lost=lost
        )
        clusters = segmentation.segment(noisy, angle_offsets, sigmas=self.noise.sensor_sigmas(bad))
        owners = self._owners(sensed_ids)
        self.frame_truth.put(LidarFrame(sensed_ids, noisy, labels, list(w.ids)))
        s = clusters.sensor
        self.tracks.step(
            now_s,
            Measurements(
                owners[s],
                clusters.range_m,
                wrap_rad(headings[s] + clusters.bearing_rad),
                clusters.cov,
                origins[s],
                clusters.span_m,
            ),
        )
        self.frames += 1
        self.measurements += len(s)

    @property
    def tracks_t_s(self) -> float | None:
        """The instant every track is predicted to (the last LIDAR frame), None before the first."""
        return self.tracks.t_s

    def local_map(self, vehicle_id: str):
        """The confirmed tracks of an AV (tracking.Gaussians), empty if it has not sensed yet."""
        return self.tracks.confirmed(self.owner.get(vehicle_id, -1))

    def label_tracks(self, vehicle_id: str, now_s: float) -> int:
        """Label the AV's confirmed tracks with the fresh BSMs it holds and correct their velocity."""
        held = self.heard.of(vehicle_id)
        rows = self.tracks.confirmed_rows(self.owner.get(vehicle_id, -1))
        if not held or not len(rows):
            return 0
        ids = np.fromiter(held.keys(), np.int64, len(held))
        b = np.array(list(held.values()), dtype=float).reshape(-1, 7)
        dt_s = now_s - b[:, 0]
        fresh = (dt_s <= BSM_MAX_AGE_S) & np.isfinite(b).all(axis=1)
        if not fresh.any():
            return 0
        ids, b, dt_s = ids[fresh], b[fresh], dt_s[fresh]
        vel = b[:, 3:4] * np.column_stack((np.cos(b[:, 4]), np.sin(b[:, 4])))
        centres = b[:, 1:3] + vel * dt_s[:, None]
        d = box_distance_m(self.tracks.x[rows, :2], centres, b[:, 4], b[:, 5], b[:, 6])
        t, m = np.nonzero(d <= LABEL_GATE_M)
        t, m = greedy_assign(t, m, d[t, m])
        if len(t):
            R_v = np.broadcast_to(np.eye(2) * self.bsm_vel_sigma_mps**2, (len(t), 2, 2))
            self.tracks.correct_velocity(rows[t], ids[m], vel[m], R_v, b[m, 5:7])
        return len(t)

    def superframe(self, row: int, t_s: float) -> Superframe:
        """The AV's confirmed tracks at t_s whose velocity is known well enough, as its superframe."""
        w = self.world
        if self.cfg.bsm_labels:
            self.labelled += self.label_tracks(w.ids[row], t_s)
        owner = self.owner.get(w.ids[row], -1)
        g = self.tracks.confirmed(owner, at_s=t_s)  # the estimates at t_s, whenever the last frame was
        known = (
            largest_sigma_m(self.tracks.P[self.tracks.confirmed_rows(owner), 2:, 2:]) <= SEND_MAX_SIGMA_V_MPS
        )
        g = type(g)(*(a[known] for a in g))
        self.sent += len(g.xy_m)
        return superframe_of(
            w,
            row,
            t_s,
            object_ids=g.track_ids,
            xy_m=g.xy_m,
            vel_mps=g.vel_mps,
            cov_m2=g.cov_m2,
            vel_cov_m2ps2=g.vel_cov_m2ps2,
            pos_vel_cov_m2ps=g.pos_vel_cov_m2ps,
            age_s=g.age_s,
        )

    def summary(self) -> dict[str, int]:
        return {
            "lidar_frames": self.frames,
            "lidar_clusters": self.measurements,
            "tracks_open": len(self.tracks.x),
            "superframe_objects": self.sent,
            "superframe_objects_bsm_labelled": self.labelled,
        }
