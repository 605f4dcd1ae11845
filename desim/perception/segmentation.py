"""Segmentation of LIDAR scans into per-obstacle measurements: sequential compatible nearest neighbour.

Thesis 3.2.1 (SCNN): walk each scan's hits in angular order and greedily add the next point to the
current cluster when it is compatible with the cluster's last point, else start a new cluster; the
last cluster joins the first when they meet across beam 0. Compatible: closer than
max(gap_m, gap_factor * r * step) to the last point at range r, with at most max_missing_beams
beams without a hit in between (a void between two vehicles separates them). The range-scaled term
is the adaptive breakpoint threshold r sin(step) / sin(incidence - step) of Borges & Aldon (2004)
for small steps: adjacent hits on one surface seen at incidence angle >= asin(1 / gap_factor).
Highway scenes have vehicle sides at grazing incidence, where one vehicle's points are as far
apart as two vehicles' are: on random 3-lane scenes (200 vehicles over 1.5 km, 30 sensors) the
defaults split 7-9 % of the visible vehicles into several clusters and merge 1-2.5 % into a
neighbour's cluster (incidence 10 deg: ~21 % / ~0.4 %; 3 deg: ~1 % / ~5 %); bridging no missing
beam merges ~1 % but splits ~11 % when a third of the sensors are bad (1 % beam dropout).

Each cluster gives a measurement in the sensor frame: range and bearing (counter-clockwise from the
sensor's heading) of the centroid of its points, and a (range, bearing) covariance
diag(sigma_r^2 + depth^2 / 12, extent^2 / 12 + sigma_a^2): the sensor's range variance (not averaged
over the points, which lie on different surfaces) plus a range uniform over the cluster's radial depth
(nearest to farthest point), and a bearing uniform over its angular extent (first to last point, plus
one beam) plus the angle noise. The depth term treats range like bearing: where on the vehicle the
centroid falls moves with the aspect (a side seen at grazing incidence is metres deep), and with the
sensor's 3 cm alone the tracker gated those moves out, lost the track and bore a duplicate (lane-change
setting 1 seed 1: 30 % of superframe objects were duplicates of one vehicle, 22 % of tracks younger
than 6 scans; with the term 17 % and 8 %). All sensors at once.
"""

from dataclasses import dataclass

import numpy as np

from desim.geometry import wrap_rad
from desim.perception import segmentation_core
from desim.perception.noise import LidarNoise

DEFAULT_SIGMAS = (LidarNoise().sigma_m, LidarNoise().angle_sigma_rad)
"""(range sigma m, angle sigma rad) of a regular sensor (desim.perception.noise)."""


@dataclass(frozen=True)
class Gates:
    """When the next point of a scan joins the current cluster (see the module docstring)."""

    gap_m: float = 1.2
    """Minimum break distance: below the 1.4 m between 1.8 m wide cars in 3.2 m lanes (SUMO defaults)."""
    gap_factor: float = float(1.0 / np.sin(np.radians(5.0)))
    """Break distance per beam and metre of range: incidence 5 deg (tuned on highway scenes, see module)."""
    max_missing_beams: int = 1
    """Beams without a hit a cluster may bridge: a single dropout (tuning choice, see module)."""


GATES = Gates()


@dataclass(frozen=True)
class Clusters:
    """Flat arrays, one row per cluster, ordered by sensor then first beam."""

    sensor: np.ndarray
    """(k,) index of the sensor (row of the scan)."""
    range_m: np.ndarray
    """(k,) range of the centroid of the cluster's points."""
    bearing_rad: np.ndarray
    """(k,) in (-pi, pi], counter-clockwise from the sensor's heading."""
    cov: np.ndarray
    """(k, 2, 2) covariance of (range m, bearing rad)."""
    n_points: np.ndarray
    """(k,) number of points (beams) in the cluster."""
    label: np.ndarray
    """(k,) most frequent box index among the points (ground truth), -1 without labels."""
    span_m: np.ndarray
    """(k,) extent across the line of sight: centroid range x angular extent (plus one beam)."""


def _per_sensor(value, n: int) -> np.ndarray:
    """A scalar or per-sensor value as an (n,) float array (np.broadcast_to only when needed: it is slow)."""
    value = np.asarray(value, dtype=float)
    return value if value.shape == (n,) else np.broadcast_to(value, (n,))


def segment(
    ranges_m, angle_offsets_rad=None, *, sigmas=DEFAULT_SIGMAS, hit_labels=None, gates: Gates = GATES
) -> Clusters:
    """Clusters of the (n, beams) scans; `sigmas` (range m, angle rad) are scalars or per sensor
    (LidarNoise.sensor_sigmas).

    angle_offsets_rad (n, beams) are the beams' angle errors (noise.apply_noise); hit_labels (n, beams)
    the box each beam hit (scan(..., return_index=True)), only used for the clusters' labels.
    """
    ranges_m = np.asarray(ranges_m, dtype=float)
    n, beams = ranges_m.shape
    cell = np.isfinite(ranges_m).ravel().nonzero()[0]  # row-major: by sensor, then angular order
    if not len(cell):  # no hit: no cluster
        none = np.zeros(0, dtype=np.int64)
        return Clusters(none, np.zeros(0), np.zeros(0), np.zeros((0, 2, 2)), none, none, np.zeros(0))
    pts = _Points(ranges_m, angle_offsets_rad, cell)
    cid, n_points, x_sum_m, y_sum_m = segmentation_core.clusters(
        pts.x_m, pts.y_m, pts.r_m, pts.beam, pts.sensor, pts.beams, pts.step_rad, float(gates.gap_m),
        float(gates.gap_factor), int(gates.max_missing_beams),
    )  # fmt: skip
    k = len(n_points)
    cx_m, cy_m = x_sum_m / n_points, y_sum_m / n_points
    bearing_rad = np.arctan2(cy_m, cx_m)
    c_sensor = np.zeros(k, dtype=np.int64)
    c_sensor[cid] = pts.sensor
    range_sigma_m, angle_sigma_rad = (_per_sensor(sigma, n)[c_sensor] for sigma in sigmas)
    rel_rad = wrap_rad(pts.theta_rad - bearing_rad[cid])  # angle of each point from its cluster's bearing
    rel_lo, rel_hi, r_lo_m, r_hi_m = segmentation_core.extents(cid, k, rel_rad, pts.r_m)
    extent_rad = rel_hi - rel_lo + pts.step_rad  # first to last point, plus one beam (the width it covers)
    cov = np.zeros((k, 2, 2))  # the sensor's noise plus the points' spread (uniform: extent^2 / 12)
    cov[:, 0, 0] = range_sigma_m**2 + (r_hi_m - r_lo_m) ** 2 / 12
    cov[:, 1, 1] = extent_rad**2 / 12 + angle_sigma_rad**2
    label = np.full(k, -1, dtype=np.int64) if hit_labels is None else _labels(hit_labels, cell, cid, k)
    range_m = np.hypot(cx_m, cy_m)
    return Clusters(c_sensor, range_m, bearing_rad, cov, n_points, label, range_m * extent_rad)


class _Points:
    """The hits of every scan as flat arrays, by sensor then in angular order."""

    def __init__(self, ranges_m: np.ndarray, angle_offsets_rad, cell: np.ndarray):
        beams = ranges_m.shape[1]
        self.step_rad = 2 * np.pi / beams
        self.beams = beams
        self.sensor, self.beam = np.divmod(cell, beams)
        self.r_m = ranges_m.ravel()[cell]
        theta_rad = self.beam * self.step_rad
        if angle_offsets_rad is not None:
            theta_rad = theta_rad + np.asarray(angle_offsets_rad).ravel()[cell]
        self.theta_rad = theta_rad
        self.x_m, self.y_m = self.r_m * np.cos(theta_rad), self.r_m * np.sin(theta_rad)


def _labels(hit_labels, cell: np.ndarray, cid: np.ndarray, k: int) -> np.ndarray:
    """Most frequent box index among each cluster's points (ground truth), -1 for none."""
    label = np.full(k, -1, dtype=np.int64)
    point_label = np.asarray(hit_labels).ravel()[cell].astype(np.int64) + 1  # 0: no box
    width = int(point_label.max(initial=0)) + 1
    keys, counts = np.unique(cid * width + point_label, return_counts=True)
    order = np.lexsort((-counts, keys // width))  # by cluster, most frequent label first
    owner = keys[order] // width
    top = np.ones(len(keys), dtype=bool)
    top[1:] = owner[1:] != owner[:-1]
    label[owner[top]] = keys[order][top] % width - 1
    return label
