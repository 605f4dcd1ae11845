"""Ground-truth grading of an AV's map against SUMO (README: "FN events and their verdicts").

Estimates and real vehicles are paired one to one (`assign`): each estimate goes to at most one vehicle
and each vehicle takes at most one estimate, only within `TOLERANCE_M` of the vehicle's rectangle (a LIDAR
cluster's centroid sits on the visible side of a vehicle, not at its centre, so the distance is to the
box, 0 inside it). A neighbour's estimate therefore goes to the neighbour: side by side on 3.2 m lanes
two boxes are only 1.05-1.4 m apart, within the gate of each other.
- Local miss: a real vehicle within `range_m` (the LIDAR range, perception.max_range_m) of the AV to which
  the assignment of its local map gives no estimate (missed), or an estimate uncertain beyond
  `SIGMA_TOLERANCE_M` (mis-estimated).
  Every local miss is recorded in `detections`, with `covering_avs` (AVs whose superframe reached
  the AV within fusion.window_s and whose reference position is within `range_m` of the vehicle)
  and `seen_by_avs` (those of them whose LIDAR hit the vehicle in the frame of that superframe).
- FN event (summary `fn_events`, `success_pct`): a local miss with `seen_by_avs >= 1`, i.e. in an
  interaction: the thesis judges an FN only where another AV's shared view holds the region (3.2
  step 4: "a comparison can be made only in regions that are observable to the other agents"; 4.1.1:
  a reading is an FN "if this reading can be corrected by the fused map data"; 5: FNs "resolved due
  to the interaction"). Misses nobody else observed (`*_all` keys) cannot be resolved by sharing.
- Passed: after the fusion decision the assignment of the AV's map gives the vehicle an estimate with a
  sigma within tolerance; failed otherwise.
- Ghost: an object the AV accepted from the fused map (case a) or a correction it accepted (case c)
  that no vehicle takes in the assignment of its whole map against every other vehicle (a duplicate of
  a tracked vehicle, or a point in the gap between two tracked neighbours, is a ghost; those within the
  gate of a vehicle are also counted apart, the others are the thesis's ghosts, 5: "no existence of any
  obstacle within the predicted distance").
Both maps are assigned against every other vehicle, not only those within range, so an estimate of a
vehicle whose centre is just beyond `range_m` is not taken by one within it. Only the vehicles that can
matter are measured (`Neighbours`: those within range or near enough to an estimate; every other one is
provably beyond the gate of every estimate), so grading an evaluation costs the vehicles around the AV,
not all of the run's: the pairs, misses and nearest vehicles are those of the whole World.
"""

from typing import NamedTuple

import numpy as np
from scipy.optimize import linear_sum_assignment

from desim.geometry import box_frames
from desim.truth import grading_core

TOLERANCE_M = 1.5
"""Design choice: the assignment gate; an estimate more than 1.5 m from a vehicle's box is not that vehicle
(about half a 3.2 m lane)."""
SIGMA_TOLERANCE_M = 2.0
"""Design choice: a position sigma above 2 m (largest axis) is too uncertain to count as seen."""


class Neighbours(NamedTuple):
    """The other vehicles an evaluation's grading needs (World rows, in World order); every vehicle left out
    has its box farther than `clear_m` from every point the neighbours were found for."""

    rows: np.ndarray
    clear_m: float

    @classmethod
    def of(cls, world, row: int, own_xy_m, points_xy_m: np.ndarray, range_m: float) -> "Neighbours":
        """Vehicles other than `row` whose centre is within R of the AV at own_xy_m: R covers range_m and
        reaches TOLERANCE_M + 1 m past the boxes of vehicles at the farthest point. A vehicle left out is
        farther from a point than R - (the point's distance from the AV) - (the half diagonal of the
        largest box): a box lies within its half diagonal of its centre. A point or size not finite: every
        vehicle."""
        if not 0 <= row < world.n:
            raise IndexError(f"Neighbours.of: row {row} is not a World row (0..{world.n - 1})")
        points = np.ascontiguousarray(points_xy_m, float).reshape(-1, 2)
        own_x_m, own_y_m = (float(v) for v in own_xy_m)
        rows, clear_m = grading_core.neighbour_rows(
            world.x_m, world.y_m, world.length_m, world.width_m, row, own_x_m, own_y_m, points, range_m,
            TOLERANCE_M,
        )  # fmt: skip
        return cls(rows, clear_m)


def every_other(world, row: int) -> np.ndarray:
    """World rows of every vehicle but `row` (the AV graded), in World order."""
    return np.flatnonzero(np.arange(world.n) != row)


def boxes(world, rows: np.ndarray) -> tuple:
    """The boxes of the vehicles at World rows `rows`, framed for distances (desim.geometry.box_frames)."""
    return box_frames(
        np.column_stack((world.x_m[rows], world.y_m[rows])),
        *(a[rows] for a in (world.heading_rad, world.length_m, world.width_m)),
    )


class Assignment(NamedTuple):
    """One-to-one pairs of p estimates and b vehicles (see `assign`)."""

    estimate: np.ndarray
    """(b,) the estimate assigned to each vehicle, -1 if none."""
    distance_m: np.ndarray
    """(b,) its distance to the vehicle's box, inf if none."""
    sigma_m: np.ndarray
    """(b,) its sigma, nan if none."""
    assigned: np.ndarray
    """(p,) bool: the estimate went to a vehicle."""


def assign(distance_m: np.ndarray, sigma_m: np.ndarray, gate_m: float = TOLERANCE_M) -> Assignment:
    """Gated one-to-one assignment from the (p, b) estimate-to-box distances and the (p,) sigmas.

    As the CLEAR MOT metrics pair hypotheses with objects (Bernardin and Stiefelhagen 2008): the most pairs
    within the gate, and among those the least total distance (a pair beyond the gate costs more than all
    allowed pairs together, so it is taken only when nothing else is left, then dropped). Deterministic:
    linear_sum_assignment has no randomness and the rows and columns keep their order (map order, World
    row order), so the same maps give the same pairs.
    """
    distance_m = np.ascontiguousarray(distance_m, float)
    sigma_m = np.ascontiguousarray(sigma_m, float)
    if distance_m.ndim != 2 or sigma_m.shape != distance_m.shape[:1]:
        raise ValueError(
            f"assign: distances (p, b) and one sigma per estimate; got {distance_m.shape}, {sigma_m.shape}"
        )
    rows, cols, cost, ok = grading_core.gated_cost(distance_m, gate_m)
    r, c = linear_sum_assignment(cost) if len(rows) else (_NO_PAIRS, _NO_PAIRS)
    return Assignment(*grading_core.assigned_pairs(distance_m, sigma_m, rows, cols, ok, r, c))


_NO_PAIRS = np.zeros(0, np.int64)
