"""The `control` table: a row each time an AV's longitudinal or lateral state changes, and their counts."""

from collections.abc import Iterable
from typing import NamedTuple

import numpy as np
import pyarrow as pa

from desim.control.state import Step
from desim.recorder import Table

CONTROL_SCHEMA = {
    "t_s": pa.float64(),
    "av": pa.string(),
    "action": pa.string(),
    "lane": pa.string(),
    "target_lane": pa.int32(),
    "speed_mps": pa.float64(),
    "accel_mps2": pa.float64(),
    "gap_m": pa.float64(),
    "gap_rear_m": pa.float64(),
    "other_speed_mps": pa.float64(),
    "from_fusion": pa.bool_(),
}
ACTIONS = ("follow", "lane_change", "lane_change_wait", "lane_change_abort", "slow_fn", "yield")
FN_ACTIONS = frozenset(("slow_fn", "yield", "lane_change_abort"))
"""Actions that are FN reactions when fused objects caused them (following a fused leader is not one:
only braking harder than the local map alone would is)."""


class Reaction(NamedTuple):
    """One AV's change of state and what it reacts to (built by keyword)."""

    av_index: int
    """Index i of the AV in the frame's Step."""
    action: str
    """One of ACTIONS."""
    target_lane: int
    """Lane index it drives in, or changes (or waits to change) to."""
    gap_m: float
    """To the object reacted to (the leader, the stop line, the target lane's front vehicle)."""
    other_speed_mps: float
    """The object's speed along the AV's heading (NaN: none)."""
    from_fusion: bool
    """Caused by objects only fusion gave it."""
    gap_rear_m: float = np.nan
    """To the follower in the target lane (lane changes only)."""


class ReactionLog:
    """Appends reactions to the control table and counts them for the summary."""

    def __init__(self, table: Table):
        self.table = table
        self.counts = dict.fromkeys(ACTIONS, 0)
        self.fn_reactions = 0

    def add(self, step: Step, accel_mps2: np.ndarray, reactions: Iterable[Reaction]) -> None:
        """Record reactions of the step's AVs, with each AV's speed and commanded acceleration (k,)."""
        for r in reactions:
            i = r.av_index
            self.counts[r.action] += 1
            self.fn_reactions += int(r.from_fusion and r.action in FN_ACTIONS)
            self.table.append(
                t_s=step.now_s,
                av=step.ids[i],
                action=r.action,
                lane=step.lane_ids[i],
                target_lane=r.target_lane,
                speed_mps=float(step.v_mps[i]),
                accel_mps2=float(accel_mps2[i]),
                gap_m=float(r.gap_m),
                gap_rear_m=float(r.gap_rear_m),
                other_speed_mps=float(r.other_speed_mps),
                from_fusion=bool(r.from_fusion),
            )

    def summary(self, avs_taken_over: int) -> dict[str, object]:
        """The run summary's control keys."""
        c = self.counts
        return {
            "control_avs": avs_taken_over,
            "control_follows": c["follow"],
            "control_lane_changes": c["lane_change"],
            "control_lane_change_waits": c["lane_change_wait"],
            "control_lane_change_aborts": c["lane_change_abort"],
            "control_slow_fn": c["slow_fn"],
            "control_yields": c["yield"],
            "control_fn_reactions": self.fn_reactions,
        }
