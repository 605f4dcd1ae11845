"""Per-AV arrays that change only when the set of AVs under control or one of their lanes changes.

They come from the vehicle types (SUMO's car-following parameters, or control's overrides), the lanes
(SumoBridge.lane_info) and SUMO's best lanes for the route, and are rebuilt only on such a change.
"""

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from desim.config import ControlSection
from desim.control.models import IdmParams
from desim.control.state import AvState, TypeParams

STRATEGIC_LOOKAHEAD_M = 300.0
"""A lane change the route needs is sought this far (per lane to cross) before the lane stops serving it;
no discretionary change into a lane that stops serving it within that distance (assumption)."""
RIGHT, OWN, LEFT = range(3)
"""Columns of the (k, 3) route arrays: the lane right of the AV's, its own, the lane left of it."""
SIDES = np.array([[1], [-1]])
"""Lane index step of side 0 (left) and side 1 (right): the first axis of every (2, k) side array."""
BY_SIDE = slice(LEFT, None, RIGHT - LEFT)
"""The LEFT and RIGHT columns of a (k, 3) route array, in the order of SIDES."""


@dataclass(frozen=True, slots=True)
class ControlStatics:
    """Arrays of the AVs under control, (k,) unless said; index i as in the frame's Step."""

    idm: IdmParams
    """Each AV's IDM driver: v0 its type's maxSpeed x speedFactor capped by the lane's limit."""
    min_accel_mps2: np.ndarray
    """Lowest commanded acceleration: minus the type's emergency deceleration."""
    half_length_m: np.ndarray
    lane_width_m: np.ndarray
    lane_length_m: np.ndarray
    lane_index: np.ndarray
    """Int: index of its lane on its edge (0: the rightmost)."""
    side_lane_index: np.ndarray
    """(2, k) int: index of the lane left and right of it (SIDES)."""
    side_exists: np.ndarray
    """(2, k) bool: its edge has that lane."""
    side_bias_mps2: np.ndarray
    """(2, 1) MOBIL keep-right bias of a change left (+) and right (-)."""
    on_edge: np.ndarray
    """Bool: on a normal lane, not inside a junction (lane changes happen only there)."""
    no_change_needed: np.ndarray
    """(k, 3) bool: the route continues from that lane without changing lanes."""
    need_sign: np.ndarray
    """The change the AV's own lane needs for its route: +1 left, -1 right, 0 none."""
    lookahead_m: np.ndarray
    """(k, 3) how far ahead a needed change is sought (STRATEGIC_LOOKAHEAD_M per lane to cross)."""
    drivable_m: np.ndarray
    """(k, 3) metres from the lane's start that can be driven on it without changing lanes."""
    lane_end_m: np.ndarray
    """Where the AV must have left its lane (inf when the route continues from it)."""
    free_road_m: np.ndarray
    """All inf: the gap of a free road."""
    junction_xy_m: np.ndarray
    """(k, 2) centre of the stop-controlled junction ahead (NaN: none)."""
    junction_radius_m: np.ndarray


def build_statics(
    cfg: ControlSection,
    states: Sequence[AvState],
    lane_ids: Sequence[str],
    lanes: Sequence[dict],
    *,
    length_m: np.ndarray,
    lane_index: np.ndarray,
) -> ControlStatics:
    """The statics of AVs `states` on lanes `lane_ids` (whose SumoBridge.lane_info are `lanes`), of
    vehicle lengths length_m (k,), the World's lane_index (k,) of each (fixed for a lane id)."""
    k = len(states)
    lane_index = lane_index.astype(int)
    side_lane_index = lane_index + SIDES
    n_lanes = np.array([ln["lanes"] for ln in lanes])
    bias_mps2 = cfg.keep_right_bias_mps2
    params = np.array([st.params for st in states], dtype=float).reshape(k, len(TypeParams._fields))
    types = TypeParams(*params.T)  # one column (k,) per parameter
    idm = IdmParams(
        v0_mps=np.minimum(
            types.max_speed_mps, types.speed_factor * np.array([ln["max_speed_mps"] for ln in lanes])
        ),
        a_mps2=_override(types.accel_mps2, cfg.accel_mps2),
        b_mps2=_override(types.decel_mps2, cfg.decel_mps2),
        t_headway_s=_override(types.tau_s, cfg.time_headway_s),
        s0_m=_override(types.min_gap_m, cfg.min_gap_m),
    )
    offset, drivable_m = _route(states, lane_ids)
    return ControlStatics(
        idm=idm,
        min_accel_mps2=-types.emergency_decel_mps2,
        half_length_m=0.5 * length_m,
        lane_width_m=np.array([ln["width_m"] for ln in lanes]),
        lane_length_m=np.array([ln["length_m"] for ln in lanes]),
        lane_index=lane_index,
        side_lane_index=side_lane_index,
        side_exists=(side_lane_index >= 0) & (side_lane_index < n_lanes),
        side_bias_mps2=np.array([[bias_mps2], [-bias_mps2]]),
        on_edge=np.array([not lane.startswith(":") for lane in lane_ids], dtype=bool),
        no_change_needed=offset == 0,
        need_sign=np.sign(offset[:, OWN]),
        lookahead_m=STRATEGIC_LOOKAHEAD_M * np.abs(offset),
        drivable_m=drivable_m,
        lane_end_m=np.where(offset[:, OWN] != 0, drivable_m[:, OWN], np.inf),
        free_road_m=np.full(k, np.inf),
        junction_xy_m=np.array([ln["junction_xy_m"] for ln in lanes], dtype=float).reshape(k, 2),
        junction_radius_m=np.array([ln["junction_radius_m"] for ln in lanes]),
    )


def _override(column: np.ndarray, value: float | None) -> np.ndarray:
    """The vehicle types' values, or one configured value for every AV."""
    return column if value is None else np.full(len(column), value)


def _route(states: Sequence[AvState], lane_ids: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """SUMO's best lanes right of, at and left of each AV's lane: (lanes to change for the route: > 0
    left, < 0 right, (k, 3) int; drivable metres, (k, 3)). A lane the edge lacks needs no change."""
    k = len(states)
    index = [int(lane.rsplit("_", 1)[1]) if not lane.startswith(":") else 0 for lane in lane_ids]
    best = [
        [st.best_lanes.get(i + d, (0, np.inf)) for d in (-1, 0, 1)]
        for st, i in zip(states, index, strict=True)
    ]
    offset = np.array([[o for o, _ in row] for row in best], dtype=int).reshape(k, 3)
    drivable_m = np.array([[m for _, m in row] for row in best], dtype=float).reshape(k, 3)
    return offset, drivable_m
