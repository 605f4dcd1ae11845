"""Longitudinal control: IDM (Treiber et al. 2000) on the nearest perceived object ahead in the AV's lane,
on the end of a lane its route cannot continue from, and on the stop line it holds at; the smallest of
these, clipped to [-emergencyDecel, accel], is commanded.

A change of state is a reaction: "yield" (standing at a stop for a perceived object), "slow_fn" (braking
harder than its local map alone would make it, for a leader only fusion gave it), "follow" (held back by
a leader below its free-road acceleration), or back to "free" (not recorded).
"""

from typing import NamedTuple

import numpy as np

from desim.control.models import idm_accel
from desim.control.neighbours import ALL, LEAD, Neighbours
from desim.control.records import Reaction
from desim.control.state import Step
from desim.control.statics import ControlStatics
from desim.control.stops import Stops

REACTION_MPS2 = 0.1
"""An acceleration differs from another when it is lower by more than this (assumption)."""
NOT_FUSED = np.array((False,))


class Longitudinal(NamedTuple):
    """Each AV's IDM accelerations at this frame, (k,) m/s^2: the one commanded, and the ones behind its
    leaders and on a free road that tell what it reacted to; and its perceived leader."""

    accel: np.ndarray
    """Commanded: the lowest of leader, lane end and stop line, clipped to [-emergencyDecel, accel]."""
    a_lead: np.ndarray
    """Behind the perceived leader."""
    a_local: np.ndarray
    """Behind the leader among the AV's local objects only."""
    a_free: np.ndarray
    """On a free road."""
    lead: np.ndarray
    """Int: index of the perceived leader (-1: none)."""
    lead_gap_m: np.ndarray
    lead_v_mps: np.ndarray


def accelerations(
    step: Step, statics: ControlStatics, near: Neighbours, stops: Stops, idm_delta: float
) -> Longitudinal:
    """One IDM call for every AV: the perceived leader, the local-only one, free road, lane end, stop line."""
    leaders = near.nearest[:, LEAD]  # (2, k): ALL, LOCAL
    gaps_m, vs_mps = near.gap_m[leaders], near.v_along_mps[leaders]
    v, zeros, idm = step.v_mps, np.zeros(len(step.ids)), statics.idm
    a_lead, a_local, a_free, a_end, a_stop = idm_accel(
        v,
        np.array((*vs_mps, v, zeros, zeros)),
        np.array((*gaps_m, statics.free_road_m, statics.lane_end_m - step.lane_pos_m, stops.stop_gap_m)),
        idm,
        delta=idm_delta,
    )
    # with bounds never 0, min / max give np.clip's bits, cheaper
    accel = np.minimum(
        np.maximum(np.minimum(np.minimum(a_lead, a_end), a_stop), statics.min_accel_mps2), idm.a_mps2
    )
    return Longitudinal(
        accel=accel,
        a_lead=a_lead,
        a_local=a_local,
        a_free=a_free,
        lead=leaders[ALL],
        lead_gap_m=gaps_m[ALL],
        lead_v_mps=vs_mps[ALL],
    )


def longitudinal_reactions(
    step: Step, statics: ControlStatics, long: Longitudinal, stops: Stops, from_fusion: np.ndarray
) -> list[Reaction]:
    """Update each AV's longitudinal state (in place); a reaction for each change but to "free".
    from_fusion (n,) says which perceived objects came from fusion."""
    lead_fused = np.concatenate((from_fusion, NOT_FUSED))[long.lead]  # index -1: no leader
    slow_fn = lead_fused & (long.a_lead < long.a_local - REACTION_MPS2) & (long.a_lead <= long.accel + 1e-9)
    follow = (long.lead >= 0) & (long.a_lead < long.a_free - REACTION_MPS2)
    reactions = []
    flags = zip(step.states, stops.yielding.tolist(), slow_fn.tolist(), follow.tolist(), strict=True)
    for i, (st, yields, slows, follows) in enumerate(flags):
        label = "yield" if yields else "slow_fn" if slows else "follow" if follows else "free"
        if label == st.longitudinal:
            continue
        st.longitudinal = label
        if label == "free":
            continue
        reactions.append(
            Reaction(
                av_index=i,
                action=label,
                target_lane=int(statics.lane_index[i]),
                gap_m=stops.line_distance_m[i] if yields else long.lead_gap_m[i],
                other_speed_mps=long.lead_v_mps[i],
                from_fusion=bool(stops.to_fused_only[i] if yields else lead_fused[i]),
            )
        )
    return reactions
