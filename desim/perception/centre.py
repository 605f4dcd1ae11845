"""From a tracked LIDAR centroid to an estimate of the vehicle's centre, with the covariance that covers it.

A cluster's centroid lies on the faces the sensor sees; the centre lies behind them along the line of
sight. Fusion combines one car's views from several AVs, whose centroids lie on different faces (up to a
bus length apart), and grading, control and the superframe receivers all read the estimate as the
vehicle (desim.truth.consistency), so a track is sent and fused as an estimate of the centre: the
centroid moved back along the line of sight by the expected offset, its covariance plus the offset's
spread. The offset is a bias of the aspect, the same frame after frame, which filtering cannot average
out: it is added to the track's covariance at the output (the "consider" treatment of a nuisance
parameter, Bar-Shalom, Li & Kirubarajan 2001), not to the measurement noise.

Geometry: beams are evenly spaced in angle, so each visible face of a box L x W gets points in
proportion to the angle it subtends, denser where it is near; the centroid is their mean. Seen end-on and
far away (orthographic) it lies L W / (2 s) in front of the centre, s the span; `_shown` computes it in
perspective, with the part of a grazing face the segmentation splits off left out (its gates), and places
the centre so that the box's centroid lands on the measured one: along and across the line of sight. It
depends only on the box, its aspect to the line of sight and the range, so it is tabulated once per
vehicle class (`_class_table`) and interpolated for every track and frame, over ten times cheaper than
computing it (a BSM's size, rare, is computed).

The hypotheses: the vehicle's size is its BSM's where the track is labelled (J2735 VehicleSize,
`perception.bsm_labels`), else one of the vehicle classes (SUMO's vClass default sizes); the aspect is
Gaussian about the heading read from the tracked velocity (kept while the vehicle slows down) or any
aspect when none is known. Each is weighed by how well its span explains the measured one (the span's
error: beam quantisation at that range), as a full view or as a partial one (partly occluded, or a
fragment of a grazing side the segmentation split off: any shorter span, its points anywhere on the
visible outline). The offset's mean and
sigma are the moments over the hypotheses. Near and end-on the width picks the class and the sigma is a
few decimetres; a bus and a truck (2.5 and 2.4 m wide) seen end-on cannot be told apart at any range,
so the sigma holds both (about 1.2 m).
Checked against the ray caster (tests/unit/perception/test_centre.py) and on the setting-1 runs
(tests/integration/test_consistency_run.py): 95 % ellipse coverage 92.9 % (lane change) and 96.6 %
(intersection), seed 1, 2026-12-17.
"""

import hashlib
import os
from functools import cache
from pathlib import Path
from typing import NamedTuple

import numpy as np

from desim.perception import centre_core, segmentation


class VehicleClass(NamedTuple):
    """A vehicle class a detector tells apart by size: length and width (m) and its prior share."""

    length_m: float
    width_m: float
    share: float


CLASSES = (
    VehicleClass(5.00, 1.80, 0.25),  # passenger
    VehicleClass(6.50, 2.16, 0.25),  # delivery
    VehicleClass(7.10, 2.40, 0.25),  # truck
    VehicleClass(12.00, 2.50, 0.25),  # bus
)
"""Sizes: SUMO's vClass defaults (sumo.dlr.de/docs/Vehicle_Type_Parameter_Defaults.html, as in
scenarios/vtypes.add.xml). Shares: equal, a design choice: a detector does not know a scenario's mix, and
the share of views is not the share of vehicles (buses, 5 % of the setting-1 vehicles, were 14 % of the
lane-change track samples: slow, long and seen for long)."""
END_OFFSET_M = float(sum(c.share * c.length_m / 2 for c in CLASSES) / sum(c.share for c in CLASSES))
"""The classes' mean half-length (3.8 m): how far a centre lies behind an end face of an unknown class."""
SPAN_FLOOR_M = 0.1
"""Design choice: the span's error besides beam quantisation (range noise at the edges, segmentation)."""
OFFSET_FLOOR_M = 0.15
"""Design choice: the offset's error along the line of sight besides the hypotheses' spread (a face's
points are not a continuum, the centring iterations' residual)."""
ASPECT_MIN_SPEED_MPS = 2.0
"""Design choice: below this tracked speed the velocity does not tell the vehicle's heading."""
ASPECT_SIGMA_MIN_RAD = np.radians(1.0)
"""Design choice: the least error of a heading read from a tracked velocity (yaw off the path)."""
CENTROID_ITERATIONS = 3
"""Placing the centre so that its box's centroid lands on the measured one: after three the median error is
under 2 mm, at most 0.35 m at corner-on aspects where a face appears (measured, 6-50 m)."""
ASPECTS = 21
"""Aspects per track the offset is averaged over (9 deg apart when the heading is unknown)."""
OCCLUDED_SHARE = 0.1
"""Design choice: the share of views partly occluded, whose span is any shorter than the class's."""
ASPECT_NODES = 721
"""Aspects (to the line of sight) at which `_shown` is tabulated per class: 0-90 deg, 1/8 deg apart (the
box's symmetries give the rest; the 9-deg grid of an unknown heading falls on nodes). With RANGE_NODES_M,
chosen so that the lookup moves the offsets and sigmas by under a millimetre on average and at most a few
centimetres, where a grazing face drops out (test_centre.py; the dense-road run: 0.9 mm mean, 3.6 cm max).
A span longer than every hypothesis shows is weighed by the far tails, where a centimetre of span moves
the weights: there it can move the offset by a metre (1 of 5,239 updates in the lane-change setting-1 run)."""
RANGE_NODES_M = np.geomspace(0.25, 600.0, 160)
"""Ranges at which `_shown` is tabulated: log-spaced, from a box touching the sensor to past the largest
configurable LIDAR range (500 m); a range outside them is clamped."""
ACROSS_FLOOR_M = 0.35
"""The across offset's error besides the hypotheses' spread, from the lane-change setting-1 run: car tracks
at 20-130 m were 0.47 m rms across against 0.35 m predicted with a 0.15 m floor (0.31 m missing)."""


class Views(NamedTuple):
    """What a track knows about how its vehicle was seen, per track (k,): the last cluster's span (NaN: a
    point target) and range, the line of sight (world bearing), the vehicle's heading and its sigma (NaN:
    unknown; see heading_from_velocity), and its size (k, 2) length, width from its BSM (NaN: unknown)."""

    span_m: np.ndarray
    range_m: np.ndarray
    los_rad: np.ndarray
    heading_rad: np.ndarray
    heading_sigma_rad: np.ndarray
    size_m: np.ndarray


_CLASS_ROWS = tuple(np.array([getattr(c, f) for c in CLASSES]) for f in ("length_m", "width_m", "share"))
"""Length, width and share of every class, as rows."""


def _class_sizes(views: Views) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Length, width and prior weight (k, c) per track and class: the BSM's size where it has one (k,)."""
    k = len(views.span_m)
    length, width, prior = (np.repeat(row[None], k, axis=0) for row in _CLASS_ROWS)
    known = (np.isfinite(views.size_m) & (views.size_m > 0)).all(axis=1)  # J2735: 0 is "unavailable"
    length[known], width[known] = views.size_m[known, :1], views.size_m[known, 1:]
    prior[known] = np.eye(1, len(CLASSES))
    return length, width, prior, known


def heading_from_velocity(vel_mps: np.ndarray, vel_cov_m2ps2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k,) heading of each vehicle read from its tracked velocity (k, 2) and that heading's sigma (from the
    velocity covariance across the motion, at least ASPECT_SIGMA_MIN_RAD); NaN where the speed is below
    ASPECT_MIN_SPEED_MPS or the direction is too uncertain to tell."""
    speed = np.hypot(*vel_mps.T)
    normal = np.column_stack((-vel_mps[:, 1], vel_mps[:, 0])) / np.maximum(speed, 1e-9)[:, None]
    across_var = np.einsum("ki,kij,kj->k", normal, vel_cov_m2ps2, normal)
    sigma = np.maximum(np.sqrt(np.maximum(across_var, 0.0)) / np.maximum(speed, 1e-9), ASPECT_SIGMA_MIN_RAD)
    known = (speed >= ASPECT_MIN_SPEED_MPS) & (3 * sigma < np.pi / 2)
    heading = np.arctan2(vel_mps[:, 1], vel_mps[:, 0])
    return np.where(known, heading, np.nan), np.where(known, sigma, np.nan)


def _aspects(views: Views) -> tuple[np.ndarray, np.ndarray]:
    """(k, ASPECTS) aspects the vehicle may be seen at and their prior weights: Gaussian about its heading
    (within +-3 sigma), or every aspect alike where the heading is unknown (NaN)."""
    known = np.isfinite(views.heading_rad)[:, None]
    z = np.linspace(-3.0, 3.0, ASPECTS)
    aspect = np.where(known[:, 0], views.heading_rad - views.los_rad, 0.0)
    sigma = np.where(known[:, 0], views.heading_sigma_rad, 0.0)
    theta = np.where(known, aspect[:, None] + sigma[:, None] * z, np.linspace(-np.pi / 2, np.pi / 2, ASPECTS))
    weight = np.where(known, np.exp(-0.5 * z**2), 1.0)
    return theta, weight / weight.sum(axis=1, keepdims=True)


def _face_points(
    foot_x, foot_y, c_m, p1, p2, beam_step_rad: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Angle that the part of a face p1-p2 ((x, y) pairs) the segmentation keeps subtends from the sensor
    (origin), and the mean point of beams spread evenly in angle over it. The face's line is c_m away, its
    foot in the unit direction (foot_x, foot_y); a beam at psi off the foot hits c / cos psi away, whose
    mean over psi integrates in closed form (ln cos psi). Consecutive hits are c step / cos^2 psi apart, so
    the segmentation (its gates) keeps the part with psi up to the incidence limit or the minimum break
    distance; the rest splits off."""
    (p1x, p1y), (p2x, p2y) = p1, p2
    psi1 = np.arctan2(foot_x * p1y - foot_y * p1x, foot_x * p1x + foot_y * p1y)
    psi2 = np.arctan2(foot_x * p2y - foot_y * p2x, foot_x * p2x + foot_y * p2y)
    gates = segmentation.GATES
    kept = np.maximum(
        np.arccos(1.0 / gates.gap_factor),
        np.arccos(np.sqrt(np.minimum(c_m * beam_step_rad / gates.gap_m, 1.0))),
    )
    psi1, psi2 = np.clip(psi1, -kept, kept), np.clip(psi2, -kept, kept)
    dpsi = psi2 - psi1
    safe = np.where(np.abs(dpsi) < 1e-12, 1e-12, dpsi)
    dlog = np.log(np.maximum(np.cos(psi2), 1e-12)) - np.log(np.maximum(np.cos(psi1), 1e-12))
    mx = c_m / safe * (foot_x * dpsi + foot_y * dlog)
    my = c_m / safe * (foot_y * dpsi - foot_x * dlog)
    return np.abs(dpsi), mx, my


def _shown(length, width, theta, range_m, beam_step_rad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(k, c, a) span a box L x W (k, c, 1) at aspect theta (k, 1, a) shows to a sensor whose cluster
    centroid is range_m (k,) away on the line of sight, and where its centre lies from the centroid, along
    and across that line. In perspective: each visible face gets points in proportion to the angle it
    subtends (the beams are evenly spaced in angle), denser where it is near. Of each axis's two faces the
    one nearer the sensor is seen when the sensor is outside that axis's slab. The centre starts at the
    orthographic offset L W / (2 s) behind the centroid and is moved until the centroid lands on it."""
    c, si = np.cos(theta), np.sin(theta)
    r_c = range_m[:, None, None]
    d = r_c + length * width / (2 * (width * np.abs(c) + length * np.abs(si)))  # first guess
    e = np.zeros_like(d)
    shape = (2, *d.shape)
    ux = np.broadcast_to(np.stack((c, -si)), shape)  # axis 0 along the vehicle, axis 1 across
    uy = np.broadcast_to(np.stack((si, c)), shape)
    h = np.broadcast_to(np.stack((length / 2, width / 2)), shape)
    vx, vy = ux[::-1] * h[::-1], uy[::-1] * h[::-1]  # the other axis's half vector spans each face
    for _ in range(CENTROID_ITERATIONS):
        along_axis = ux * d + uy * e  # the centre's coordinate on each axis
        side = -np.sign(along_axis)  # the face nearer the sensor
        mx, my = d + side * h * ux, e + side * h * uy
        angle, px, py = _face_points(
            -side * ux,
            -side * uy,
            np.maximum(np.abs(along_axis) - h, 1e-6),
            (mx - vx, my - vy),
            (mx + vx, my + vy),
            beam_step_rad,
        )
        angle = np.where(np.abs(along_axis) > h, angle, 0.0)
        total = np.maximum(angle.sum(axis=0), 1e-12)
        cx, cy = (angle * px).sum(axis=0) / total, (angle * py).sum(axis=0) / total
        d, e = d + (r_c - cx), e - cy
    return r_c * total, d - r_c, e


TABLE_CACHE = Path(__file__).with_name("__pycache__")
"""Where built class tables are kept (as numba keeps compiled code beside the sources); unwritable: none."""


@cache
def _class_table(beam_step_rad: float) -> np.ndarray:
    """(c * ranges * aspects, 3) `_shown` (span, along and across offset) of every class at RANGE_NODES_M and
    ASPECT_NODES aspects, flattened in that order: built at first use per beam step (0.5 s of CPU) and kept
    in TABLE_CACHE, keyed by this module's source, the segmentation's gates, the step and numpy's version."""
    key = hashlib.sha256(
        Path(__file__).read_bytes()
        + repr((segmentation.GATES, float(beam_step_rad), np.__version__)).encode()
    ).hexdigest()[:20]
    path = TABLE_CACHE / f"centre_table_{key}.npy"
    try:
        return np.load(path)
    except (OSError, ValueError, EOFError):  # none yet, or unreadable: built again
        pass
    length = np.array([c.length_m for c in CLASSES])[None, :, None]
    width = np.array([c.width_m for c in CLASSES])[None, :, None]
    aspect = np.linspace(0.0, np.pi / 2, ASPECT_NODES)[None, None, :]
    table = np.stack(_shown(length, width, aspect, RANGE_NODES_M, beam_step_rad))  # (3, ranges, c, aspects)
    table = np.ascontiguousarray(table.transpose(2, 1, 3, 0)).reshape(-1, 3)  # (c x ranges x aspects, 3)
    try:  # written whole, then renamed: concurrent runs never read a partial table
        TABLE_CACHE.mkdir(exist_ok=True)
        partial = path.with_name(f"{path.stem}.{os.getpid()}.partial")
        with open(partial, "wb") as out:
            np.save(out, table)
        os.replace(partial, path)
    except OSError:
        pass
    return table


def _tabulated(theta, range_m, beam_step_rad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`_shown` (k, c, a) of every class at aspects theta (k, a) and ranges range_m (k,), interpolated in
    _class_table (bilinear in aspect and log range; desim.perception.centre_core.tabulated). A box looks the
    same turned half a turn, and mirrored across the line of sight but for the across offset's sign, so
    every aspect folds onto 0-90 deg."""
    n_r, n_a = len(RANGE_NODES_M), ASPECT_NODES
    r0_m, r1_m = float(RANGE_NODES_M[0]), float(RANGE_NODES_M[-1])
    return tuple(
        centre_core.tabulated(
            np.ascontiguousarray(theta, dtype=float),
            np.asarray(range_m, dtype=float),
            _class_table(beam_step_rad),
            len(CLASSES),
            n_r,
            n_a,
            r0_m,
            r1_m,
            (n_a - 1) / (np.pi / 2),
            (n_r - 1) / np.log(r1_m / r0_m),
        )  # fmt: skip
    )


def centre_offsets(views: Views, beam_step_rad: float) -> np.ndarray:
    """(k, 4) where the centre lies from each cluster's centroid: along the line of sight (away from the
    sensor), its sigma, across it (90 deg counter-clockwise), its sigma. The moments over the (class,
    aspect) hypotheses and, for each, a full or a partial view of it (the module; centre_core.offsets).
    A point target (NaN span) gives zeros."""
    span_m = np.where(np.isnan(views.span_m), 1.0, views.span_m)
    span_sigma_m = np.hypot(views.range_m * beam_step_rad / np.sqrt(6.0), SPAN_FLOOR_M)
    length, width, prior, known = _class_sizes(views)
    theta, aspect_weight = _aspects(views)
    shown_m, along, across = _tabulated(theta, views.range_m, beam_step_rad)
    if known.any():  # a BSM's size: computed directly
        direct = _shown(
            length[known][:, :, None],
            width[known][:, :, None],
            theta[known, None, :],
            views.range_m[known],
            beam_step_rad,
        )
        for table, value in zip((shown_m, along, across), direct, strict=True):
            table[known] = value
    out = centre_core.offsets(
        span_m, span_sigma_m, shown_m, along, across, length, width, theta, prior, aspect_weight,
        OCCLUDED_SHARE, (1 - OCCLUDED_SHARE) / np.sqrt(2 * np.pi), OFFSET_FLOOR_M, ACROSS_FLOOR_M,
    )  # fmt: skip
    out[np.isnan(views.span_m)] = 0.0
    return out


def centre_estimates(
    xy_m: np.ndarray, cov_m2: np.ndarray, los_rad: np.ndarray, offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Centre estimates (k, 2) and covariances (k, 2, 2) of centroid estimates xy_m, cov_m2 seen along the
    world bearings los_rad (k,), the centre placed by `offsets` (k, 4) (centre_offsets; compiled:
    centre_core.estimates)."""
    return centre_core.estimates(xy_m, cov_m2, np.asarray(los_rad, dtype=float), offsets)
