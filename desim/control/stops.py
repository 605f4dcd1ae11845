"""Stop-controlled junctions (all-way stop, stop sign): stop at the line, then go only when no perceived
object is in the junction area or reaches it within control.yield_window_s.

An AV's stop phase goes "approach" (a stop line ahead) -> "hold" (standing at the line) -> "released";
entering a new lane restarts it (AvState.stop_phase). AVs drawn as stop runners never approach.
"""

from typing import NamedTuple

import numpy as np

from desim.config import ControlSection
from desim.control.geometry import approaching_conflict
from desim.control.neighbours import Neighbours
from desim.control.perceived import Perceived
from desim.control.state import Step
from desim.control.statics import ControlStatics

STOPPED_MPS = 0.5
STOP_ZONE_M = 4.0
"""An AV stands at the stop line when slower than STOPPED_MPS within STOP_ZONE_M of it (assumption)."""
STOP_BEFORE_M = 1.0
"""The front bumper halts about this far before the line (assumption)."""


class Stops(NamedTuple):
    """Each AV's stop decision at this frame, (k,)."""

    yielding: np.ndarray
    """Bool: standing at the line for a perceived object in or near the junction."""
    to_fused_only: np.ndarray
    """Bool: yielding, and only to objects from fusion."""
    line_distance_m: np.ndarray
    """From the front bumper to the end of its lane (the stop line where there is one)."""
    holding: np.ndarray
    """Bool: stopping at, or standing at, the line."""
    stop_gap_m: np.ndarray
    """IDM gap to the line as to a standing vehicle (inf where not holding): with the jam distance s0,
    the AV halts STOP_BEFORE_M before the line."""


def advance_stops(
    step: Step, statics: ControlStatics, perceived: Perceived, near: Neighbours, cfg: ControlSection
) -> Stops:
    """Advance the stop phase of every AV with a stop line ahead (in place) and say which hold or yield."""
    k = len(step.states)
    line_distance_m = statics.lane_length_m - step.lane_pos_m
    waiting = [i for i, st in enumerate(step.states) if st.stop_phase in ("approach", "hold")]
    if not waiting:
        nobody = np.zeros(k, bool)  # read only
        return Stops(nobody, nobody, line_distance_m, nobody, statics.free_road_m)
    yielding, to_fused_only, holding = np.zeros(k, bool), np.zeros(k, bool), np.zeros(k, bool)
    blocked, blocked_local = _junction_blocked(statics, perceived, near, cfg, k)
    for i in waiting:
        st = step.states[i]
        if st.stop_phase == "approach" and step.v_mps[i] < STOPPED_MPS and line_distance_m[i] < STOP_ZONE_M:
            st.stop_phase = "hold"
        if st.stop_phase == "hold":
            if blocked[i]:
                yielding[i], to_fused_only[i] = True, not blocked_local[i]
            else:
                st.stop_phase = "released"
        holding[i] = st.stop_phase != "released"
    stop_gap_m = np.where(holding, line_distance_m + statics.idm.s0_m - STOP_BEFORE_M, np.inf)
    return Stops(yielding, to_fused_only, line_distance_m, holding, stop_gap_m)


def _junction_blocked(
    statics: ControlStatics, perceived: Perceived, near: Neighbours, cfg: ControlSection, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """(k,) bool each: some perceived object is in or approaching the junction ahead of the AV, among
    all its objects / among its local ones; objects queued behind the AV in its lane do not count."""
    centre, radius, owner = statics.junction_xy_m, statics.junction_radius_m, perceived.owner
    has = np.isfinite(centre[owner, 0]) & ~((near.dx_m < 0) & near.in_lane)
    conflict = np.zeros(len(owner), bool)
    conflict[has] = approaching_conflict(
        perceived.xy_m[has],
        perceived.vel_mps[has],
        centre[owner[has]],
        radius[owner[has]],
        search_radius_m=cfg.yield_radius_m,
        window_s=cfg.yield_window_s,
        min_speed_mps=cfg.approach_speed_mps,
    )
    blocked = np.bincount(owner[conflict], minlength=k) > 0
    blocked_local = np.bincount(owner[conflict & ~perceived.from_fusion], minlength=k) > 0
    return blocked, blocked_local
