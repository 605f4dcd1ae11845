"""Lateral control: lane changes on the perceived lanes beside the AV, made only into a safe gap.

A change the route needs (SUMO's best lanes: within STRATEGIC_LOOKAHEAD_M per lane of where the lane
stops serving the route), else a discretionary one when MOBIL's incentive (politeness 0, keep-right
bias; Kesting et al. 2007) asks for it, is made only if the perceived target lane passes MOBIL's safety
criterion; otherwise the AV waits ("lane_change_wait"; "lane_change_abort" when only objects from fusion
make the gap unsafe), and stops at the end of a lane it must leave (longitudinal control). SUMO makes no
change of its own (bridge.AV_LANE_CHANGE_MODE): a "lane_change" reaction is the request to make.
"""

from typing import NamedTuple

import numpy as np

from desim.config import ControlSection
from desim.control.longitudinal import Longitudinal
from desim.control.models import gap_accepted, idm_accel
from desim.control.neighbours import ALL, FRONTS, LOCAL, REARS, Neighbours
from desim.control.records import Reaction
from desim.control.state import Step
from desim.control.statics import BY_SIDE, OWN, SIDES, ControlStatics


class Sides(NamedTuple):
    """The perceived lanes left and right of every AV, (2, k) each: side 0 left, side 1 right."""

    incentive_mps2: np.ndarray
    """MOBIL incentive: the acceleration gained behind the target lane's leader, less the threshold and
    the keep-right bias (a left change needs more gain, a right one less)."""
    safe: np.ndarray
    """Bool: the gap passes MOBIL's safety criterion on all perceived objects."""
    safe_local: np.ndarray
    """Bool: ... on the AV's local objects only."""
    gap_front_m: np.ndarray
    gap_rear_m: np.ndarray
    v_front_mps: np.ndarray
    """The target lane's front vehicle's speed along the AV's heading (NaN: none)."""


def side_lanes(
    step: Step, statics: ControlStatics, near: Neighbours, long: Longitudinal, cfg: ControlSection
) -> Sides:
    """Gaps, MOBIL incentive and safety of the lanes beside every AV."""
    fronts, rears = near.nearest[:, FRONTS], near.nearest[:, REARS]  # (ALL / LOCAL, side, k)
    # beside the AV a LIDAR sees a flank: the point is near the middle of a vehicle of unknown length
    extra_m = cfg.side_margin_m - cfg.object_margin_m
    gap_front_m, v_front_mps = near.gap_m[fronts] - extra_m, near.v_along_mps[fronts]
    gap_rear_m = near.gap_m[rears] - extra_m
    safe = gap_accepted(
        step.v_mps,
        v_front_mps,
        gap_front_m,
        near.v_along_mps[rears],
        gap_rear_m,
        statics.idm,
        safe_decel_mps2=cfg.safe_decel_mps2,
    )
    a_target = idm_accel(step.v_mps, v_front_mps[ALL], gap_front_m[ALL], statics.idm, delta=cfg.idm_delta)
    return Sides(
        incentive_mps2=a_target - long.a_lead - cfg.lane_change_threshold_mps2 - statics.side_bias_mps2,
        safe=safe[ALL],
        safe_local=safe[LOCAL],
        gap_front_m=gap_front_m[ALL],
        gap_rear_m=gap_rear_m[ALL],
        v_front_mps=np.where(fronts[ALL] >= 0, v_front_mps[ALL], np.nan),
    )


def lateral_reactions(
    step: Step,
    statics: ControlStatics,
    near: Neighbours,
    long: Longitudinal,
    holding: np.ndarray,
    cfg: ControlSection,
) -> list[Reaction]:
    """Decide every AV's lane change (its state updated in place): a "lane_change" reaction for each change
    to request, a "lane_change_wait" / "lane_change_abort" one when a wanted change starts being refused.
    holding (k,) bool: AVs stopping at a line, which change no lane."""
    lc_until_s = np.array([st.lc_until_s for st in step.states])
    free = statics.on_edge & (step.now_s >= lc_until_s) & ~holding
    if not free.any():
        return []
    # a lane serves the route if it needs no change or does so only beyond the look-ahead
    serves = statics.no_change_needed | (statics.drivable_m - step.lane_pos_m[:, None] >= statics.lookahead_m)
    need = np.where(serves[:, OWN], 0, statics.need_sign)
    # a side is valid if the lane exists and the route allows it: needed, or the lane there serves it
    valid = free & statics.side_exists & ((need == SIDES) | serves[:, BY_SIDE].T)
    # only these can want a change: a route need, a leader holding the AV back (a left change gains
    # at most a_free - a_lead), or a lane to its right (keep right)
    gain_left = cfg.lane_change_threshold_mps2 + cfg.keep_right_bias_mps2
    if not (valid & ((need != 0) | (long.a_lead < long.a_free - gain_left) | valid[1])).any():
        for st, n in zip(step.states, need.tolist(), strict=True):
            if n == 0:
                st.lateral = ""
        return []
    sides = side_lanes(step, statics, near, long, cfg)
    incentive = np.where(valid, sides.incentive_mps2, -np.inf)
    # the side a need asks for, else the one of the larger incentive
    side = np.where(need > 0, 0, np.where(need < 0, 1, incentive.argmax(axis=0)))
    cols = np.arange(len(step.ids))
    wanted = valid[side, cols] & ((need != 0) | (incentive[side, cols] > 0))
    targets = statics.side_lane_index[side, cols]
    return _changes(step, sides, wanted, need, side, targets, hold_s=cfg.lane_change_hold_s)


def _changes(step: Step, sides: Sides, wanted, need, side, targets, *, hold_s: float) -> list[Reaction]:
    """The per-AV lane change decisions, (k,) each: whether it wants a change, the change its route needs
    (+1 left, -1 right, 0 none), the side chosen (0 left, 1 right) and the lane index there."""
    reactions = []
    per_av = zip(step.states, wanted.tolist(), need.tolist(), side.tolist(), targets.tolist(), strict=True)
    for i, (st, wants, n, j, target) in enumerate(per_av):
        if not wants:
            if st.lateral and n == 0:
                st.lateral = ""
            continue
        if sides.safe[j, i]:
            st.lc_until_s, st.lateral = step.now_s + hold_s, ""
            label = "lane_change"
        else:
            label = "lane_change_abort" if sides.safe_local[j, i] else "lane_change_wait"
            if label == st.lateral:
                continue
            st.lateral = label
        reactions.append(
            Reaction(
                av_index=i,
                action=label,
                target_lane=target,
                gap_m=sides.gap_front_m[j, i],
                gap_rear_m=sides.gap_rear_m[j, i],
                other_speed_mps=sides.v_front_mps[j, i],
                from_fusion=label == "lane_change_abort",
            )
        )
    return reactions
