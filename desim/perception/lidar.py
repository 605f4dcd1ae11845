"""2-D LIDAR: ranges from many sensors to oriented vehicle rectangles, with occlusion, in one call.

Thesis 4.1: 360 deg at 0.5 deg (720 beams), 120 m, a single scan plane; the nearest hit along a
beam occludes everything behind it. Beam k of sensor i points at heading_i + k * 2 pi / beams.

Each ray meets a box in the box's own frame (slab method). The work is culled twice: a sensor
only considers boxes whose centre lies within range + half diagonal, and a box only the beams
inside the angular interval its corners span as seen from the sensor, so the cost follows the
number of (sensor, box, beam) triples that can hit rather than sensors x beams x boxes.
"""

from functools import cache

import numpy as np

from desim.config import PerceptionSection
from desim.geometry import wrap_rad
from desim.perception import lidar_core

BEAMS = PerceptionSection().beams
"""Beams per revolution for direct callers: the scenario default (thesis 4.1: 360 deg at 0.5 deg)."""
MAX_RANGE_M = PerceptionSection().max_range_m
"""Maximum range for direct callers: the scenario default (thesis 4.1: 120 m)."""
_CORNER_X, _CORNER_Y = np.array([1.0, 1.0, -1.0, -1.0]), np.array([1.0, -1.0, 1.0, -1.0])  # times half L, W


@cache
def _beam_directions(beams: int) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of beam k's angle from beam 0, k * 2 pi / beams (cached, read-only)."""
    beam_rad = np.arange(beams) * (2 * np.pi / beams)
    cos_k, sin_k = np.cos(beam_rad), np.sin(beam_rad)
    cos_k.flags.writeable = sin_k.flags.writeable = False
    return cos_k, sin_k


def _candidate_pairs(origins_xy, box_centers_xy, half_diag_m, max_range_m, self_index):
    """(sensor, box) index arrays of the boxes that may be within range of each sensor."""
    d_m = np.hypot(
        box_centers_xy[None, :, 0] - origins_xy[:, None, 0],
        box_centers_xy[None, :, 1] - origins_xy[:, None, 1],
    )
    near = d_m <= max_range_m + half_diag_m[None, :]
    if self_index is not None:
        own = np.asarray(self_index)
        rows = (own >= 0).nonzero()[0]
        near[rows, own[rows]] = False
    return near.nonzero()


def _beam_intervals(ox_m, oy_m, half_l_m, half_w_m, rel_heading_rad, beams):
    """First beam and beam count covering each box, from the box-frame sensor origin (ox, oy).

    The corners' bearings are taken relative to the bearing of the box centre (a box seen from
    outside spans less than pi, so these never wrap); beams within 1e-6 beam of a corner count in.
    A sensor inside (or on) a box gets every beam.
    """
    step_rad = 2 * np.pi / beams
    corner_x = _CORNER_X * half_l_m[:, None] - ox_m[:, None]
    corner_y = _CORNER_Y * half_w_m[:, None] - oy_m[:, None]
    centre_rad = np.arctan2(-oy_m, -ox_m)
    delta_rad = wrap_rad(np.arctan2(corner_y, corner_x) - centre_rad[:, None])
    centre_rel_rad = centre_rad - rel_heading_rad  # box-frame centre bearing minus sensor heading
    first = np.ceil((centre_rel_rad + delta_rad.min(axis=1)) / step_rad - 1e-6).astype(np.int64)
    last = np.floor((centre_rel_rad + delta_rad.max(axis=1)) / step_rad + 1e-6).astype(np.int64)
    count = np.minimum(last - first + 1, beams)
    inside = (np.abs(ox_m) <= half_l_m * (1 + 1e-9)) & (np.abs(oy_m) <= half_w_m * (1 + 1e-9))
    return np.where(inside, 0, first % beams), np.where(inside, beams, count)


def scan(
    origins_xy,
    headings_rad,
    box_centers_xy,
    box_headings_rad,
    box_lengths_m,
    box_widths_m,
    *,
    beams=BEAMS,
    max_range_m=MAX_RANGE_M,
    self_index=None,
    return_index=False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Ranges (n_sensors, beams) in m, inf where nothing is hit within max_range_m.

    origins_xy (n, 2) and headings_rad (n,) place the sensors; boxes are vehicle rectangles:
    centre (m, 2), heading (m,), length along the heading and width across (m,). self_index[i] is
    sensor i's own box, never hit (None: no exclusion; a negative entry: none for that sensor).
    A sensor inside a box sees that box's boundary where the beam leaves it. With return_index,
    also returns the (n, beams) index of the box each beam hit, -1 for none (a tie: either box).
    """
    origins_xy = np.asarray(origins_xy, dtype=float).reshape(-1, 2)
    headings_rad = np.asarray(headings_rad, dtype=float).reshape(-1)
    centers_xy = np.asarray(box_centers_xy, dtype=float).reshape(-1, 2)
    box_h_rad = np.asarray(box_headings_rad, dtype=float).reshape(-1)
    half_l_m = 0.5 * np.asarray(box_lengths_m, dtype=float).reshape(-1)
    half_w_m = 0.5 * np.asarray(box_widths_m, dtype=float).reshape(-1)
    n = len(origins_xy)
    ranges_m = np.full(n * beams, np.inf)
    hit_index = np.full(n * beams, -1, dtype=np.int64)

    sensor, box = _candidate_pairs(
        origins_xy, centers_xy, np.hypot(half_l_m, half_w_m), max_range_m, self_index
    )
    if len(box):  # else no box is within range of any sensor
        boxes = (centers_xy, box_h_rad, half_l_m, half_w_m)
        _trace(
            origins_xy,
            headings_rad,
            boxes,
            (sensor, box),
            beams=beams,
            max_range_m=max_range_m,
            out=(ranges_m, hit_index),
        )
    ranges_m = ranges_m.reshape(n, beams)
    return (ranges_m, hit_index.reshape(n, beams)) if return_index else ranges_m


def _trace(origins_xy, headings_rad, boxes, pairs, *, beams: int, max_range_m: float, out) -> None:
    """Trace every beam of every candidate (sensor, box) pair into `out` = (ranges_m, hit_index), flat
    (n * beams,): the nearest hit of each beam, and the box it hit (the sensor in each box's frame and the
    beams' intervals here, the beams in desim.perception.lidar_core)."""
    centers_xy, box_h_rad, half_l_m, half_w_m = boxes
    (sensor, box), (ranges_m, hit_index) = pairs, out
    cos_b, sin_b = np.cos(box_h_rad[box]), np.sin(box_h_rad[box])
    rel_x, rel_y = (origins_xy[sensor] - centers_xy[box]).T
    ox_m, oy_m = rel_x * cos_b + rel_y * sin_b, -rel_x * sin_b + rel_y * cos_b  # sensor in the box frame
    beam0_rad = headings_rad[sensor] - box_h_rad[box]  # beam 0 in the box frame
    hl_m, hw_m = half_l_m[box], half_w_m[box]
    first, count = _beam_intervals(ox_m, oy_m, hl_m, hw_m, beam0_rad, beams)
    cos0, sin0 = np.cos(beam0_rad), np.sin(beam0_rad)
    cos_k, sin_k = _beam_directions(beams)  # beam k: beam 0 rotated by these
    lidar_core.trace(
        sensor, box, first, count, -hl_m - ox_m, hl_m - ox_m, -hw_m - oy_m, hw_m - oy_m, cos0, sin0, cos_k,
        sin_k, beams, float(max_range_m), ranges_m, hit_index,
    )  # fmt: skip
