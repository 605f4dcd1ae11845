"""Are the track covariances honest? Position NEES of every AV's confirmed tracks against SUMO's truth.

At each LIDAR frame (the `sensing` schedule, after perception) the confirmed tracks of the AVs that just
sensed are associated one-to-one with the true vehicles (`scipy.optimize.linear_sum_assignment` on the
distance to the truth point, per AV), a pair gated at TOLERANCE_M from the vehicle's box: the grading's
rule of "an estimate of that vehicle" (desim.truth.grading). For each pair, e = estimate - truth point:
NEES e^T P^-1 e (2 dof) and whether the truth lies in the 95 % ellipse (NEES <= chi2(2, 0.95) = 5.991),
the consistency test of Bar-Shalom, Li & Kirubarajan (2001) 5.4.2: honest covariances give a NEES mean
of 2 and a 95 % coverage near 95 %. Online accumulators only (counts and sums; the line-of-sight sigma
and the range go to fixed-bin histograms for their quantiles).

Truth point: the vehicle's box centre. The fusion combines views of one car from several AVs; their
LIDAR centroids lie on the faces each AV sees, up to a car length (a bus: 12 m) apart, and the only
point all of them estimate in common is the centre; so tracks are sent and fused as centre estimates
(desim.perception.centre). Measured on the setting-1 runs (seed 1) before that: against the centroid of
the vehicle's points in the frame the tracks covered 84-90 % (NEES mean 12-1800: outliers), against the
centre 2-4 % (line-of-sight sigma 4 cm, offsets of 1-6 m).
Superframes send these covariances in 0.01 m^2 rounded up (desim.messages.superframe): at the smallest
sigma of a centre estimate (0.35 m) that inflates a variance by under 10 %, so the encoding keeps them.
"""

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from desim.geometry import box_distance_pairs_m, inv2
from desim.truth.fn_events import percent
from desim.truth.grading import TOLERANCE_M

CHI2_2DOF_95 = 5.991  # scipy.stats.chi2.ppf(0.95, 2) = 5.9915
SIGMA_BINS_M = np.linspace(0.0, 5.0, 501)
"""Design choice: line-of-sight sigma histogram, 1 cm bins to 5 m (beyond: the last bin)."""
RANGE_BINS_M = np.linspace(0.0, 150.0, 151)
"""Design choice: range histogram, 1 m bins to 150 m (the LIDAR reaches 120 m, thesis 4.1)."""


def nees(err_m: np.ndarray, cov_m2: np.ndarray) -> np.ndarray:
    """e^T P^-1 e per row of err (k, 2), cov (k, 2, 2); the inverses by the adjugate (geometry.inv2: ~10x
    faster than np.linalg.inv's LAPACK call per matrix on a frame's tracks)."""
    return np.einsum("ki,kij,kj->k", err_m, inv2(cov_m2), err_m)


def one_to_one(track: np.ndarray, key: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """Indices of the gated pairs (track, key, cost) kept by a minimum-cost one-to-one assignment.

    Pairs whose track and key occur once are kept as they are (the usual case); the contended rest go to
    one linear_sum_assignment, unpaired entries priced beyond any sum of real costs. Keys of different
    AVs never share a track, so the one problem is the per-AV problems side by side.
    """
    t_u, t_inv, t_n = np.unique(track, return_inverse=True, return_counts=True)
    k_u, k_inv, k_n = np.unique(key, return_inverse=True, return_counts=True)
    alone = (t_n[t_inv] == 1) & (k_n[k_inv] == 1)
    rest = np.flatnonzero(~alone)
    if not len(rest):
        return np.flatnonzero(alone)
    _, ti = np.unique(t_inv[rest], return_inverse=True)
    _, ki = np.unique(k_inv[rest], return_inverse=True)
    unpaired = 1.0 + len(rest) * (1.0 + cost[rest].max())
    matrix = np.full((ti.max() + 1, ki.max() + 1), unpaired)
    index = np.full(matrix.shape, -1)
    matrix[ti, ki], index[ti, ki] = cost[rest], rest
    rows, cols = linear_sum_assignment(matrix)
    won = index[rows, cols]
    return np.sort(np.concatenate((np.flatnonzero(alone), won[won >= 0])))


class ConsistencyAccumulator:
    """Online NEES sums, 95 % ellipse count and histograms of line-of-sight sigma and range."""

    def __init__(self):
        self.samples = 0
        self.nees_sum = 0.0
        self.inside95 = 0
        self.sigma_los_hist = np.zeros(len(SIGMA_BINS_M) - 1, np.int64)
        self.range_hist = np.zeros(len(RANGE_BINS_M) - 1, np.int64)

    def add(self, err_m: np.ndarray, cov_m2: np.ndarray, los_m: np.ndarray | None = None) -> None:
        """Errors (k, 2) with their covariances (k, 2, 2); `los_m` (k, 2): sensor-to-estimate vectors."""
        if not len(err_m):
            return
        d2 = nees(err_m, cov_m2)
        self.samples += len(d2)
        self.nees_sum += float(d2.sum())
        self.inside95 += int((d2 <= CHI2_2DOF_95).sum())
        if los_m is not None:
            range_m = np.hypot(los_m[:, 0], los_m[:, 1])
            u = los_m / np.maximum(range_m, 1e-9)[:, None]
            sigma_m = np.sqrt(np.einsum("ki,kij,kj->k", u, cov_m2, u))
            self.sigma_los_hist += _histogram(sigma_m, SIGMA_BINS_M)
            self.range_hist += _histogram(range_m, RANGE_BINS_M)

    def summary(self) -> dict[str, object]:
        n = self.samples
        return {
            "track_consistency_samples": n,
            "track_nees_mean": round(self.nees_sum / n, 4) if n else None,
            "track_ellipse95_pct": percent(self.inside95, n),
            "track_sigma_los_m_q10_q50_q90": _quantiles(self.sigma_los_hist, SIGMA_BINS_M),
            "track_range_m_q10_q50_q90": _quantiles(self.range_hist, RANGE_BINS_M),
        }


def _histogram(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Counts per bin, values beyond the last edge in the last bin."""
    bins = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, len(edges) - 2)
    return np.bincount(bins, minlength=len(edges) - 1)


def _quantiles(hist: np.ndarray, edges: np.ndarray) -> list[float] | None:
    """The 10, 50 and 90 % quantiles of a histogram (bin upper edges), None when empty."""
    if not hist.sum():
        return None
    cdf = np.cumsum(hist) / hist.sum()
    return [round(float(edges[np.searchsorted(cdf, q) + 1]), 3) for q in (0.1, 0.5, 0.9)]


BRUTE_FORCE_PAIRS = 20_000
"""Up to this many (track, vehicle) pairs the candidates of `near_pairs` come from all pairs at once, beyond
from k-d trees (cheaper there; two trees cost ~40 us even for a handful of points: measured 2026-12-18)."""


def near_pairs(xy: np.ndarray, centres: np.ndarray, reach_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(i, j) index pairs of points xy (n, 2) and centres (m, 2) at most about reach_m apart: every pair
    within reach_m, and possibly some a hair beyond (1e-9 relative), which callers gate more finely."""
    if len(xy) * len(centres) <= BRUTE_FORCE_PAIRS:
        gap = xy[:, None, :] - centres[None, :, :]
        i, j = np.nonzero(np.hypot(gap[..., 0], gap[..., 1]) <= reach_m * (1.0 + 1e-9))
        return i, j
    pairs = cKDTree(xy).sparse_distance_matrix(cKDTree(centres), reach_m, output_type="ndarray")
    return pairs["i"].astype(int), pairs["j"].astype(int)


class TrackConsistency:
    """Sensing-schedule handler (after perception): grades the fresh tracks; summary keys `track_*`."""

    def __init__(self, *, world, perception, gate_m: float = TOLERANCE_M):
        """`perception`: desim.perception.pipeline.Perception (its track table and AV index)."""
        self.world, self.perception, self.gate_m = world, perception, gate_m
        self.acc = ConsistencyAccumulator()
        self.acc_bad = ConsistencyAccumulator()
        """The same for the tracks of bad-sensor AVs only (thesis 4.2: four times the variance)."""

    def on_frame(self, now_s: float, rows: np.ndarray) -> None:
        w, p = self.world, self.perception
        tracks = p.tracks
        owner_row = np.full(len(p.owner), -1)
        for r in rows:
            owner_row[p.owner[w.ids[r]]] = r
        sel = np.flatnonzero(tracks.is_confirmed & (owner_row[tracks.owner] >= 0))
        if not len(sel) or w.n < 2:
            return
        av = owner_row[tracks.owner[sel]]
        xy, cov = tracks.centres(sel, tracks.x[sel], tracks.P[sel])
        centres = np.column_stack((w.x_m, w.y_m))
        t, v = self._near(xy, av, centres)
        err = xy[t] - centres[v]
        keep = one_to_one(t, av[t] * w.n + v, np.hypot(err[:, 0], err[:, 1]))
        t, err = t[keep], err[keep]
        self.acc.add(err, cov[t], xy[t] - centres[av[t]])
        bad = w.bad_sensor[av[t]]
        self.acc_bad.add(err[bad], cov[t[bad]])

    def _near(self, xy: np.ndarray, av: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(track, vehicle) pairs within the gate of the vehicle's box, ordered by track then vehicle, the
        AV's own box left out; candidates from a k-d tree (no pass over every track and vehicle)."""
        w = self.world
        reach_m = self.gate_m + 0.5 * float(np.hypot(w.length_m, w.width_m).max())  # box corner + gate
        t, v = near_pairs(xy, centres, reach_m)
        gap_m = box_distance_pairs_m(xy[t], centres[v], w.heading_rad[v], w.length_m[v], w.width_m[v])
        keep = (gap_m <= self.gate_m) & (v != av[t])  # an AV's own box is never a target
        order = np.lexsort((v[keep], t[keep]))
        return t[keep][order], v[keep][order]

    def summary(self) -> dict[str, object]:
        bad = self.acc_bad.summary()
        keys = ("track_consistency_samples", "track_nees_mean", "track_ellipse95_pct")
        return {**self.acc.summary(), **{k.replace("track_", "track_bad_sensor_"): bad[k] for k in keys}}
