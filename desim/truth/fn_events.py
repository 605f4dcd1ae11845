"""Grading of every fusion evaluation against SUMO's truth (rules in desim.truth.grading): the
`detections` table (every local miss with its verdict), the `health` table (one row per evaluation) and
the FN keys of summary.json. Fusion never sees truth; this component reads what fusion decided (an
Evaluation) next to the World and what each LIDAR really hit (desim.truth.visibility).

Summary: `fn_events`, `fn_passed`, `fn_failed`, `success_pct` count the local misses some contributing
AV's LIDAR saw (`seen_by_avs >= 1`, the thesis's FN events); `fn_events_all`, `fn_passed_all`,
`success_all_pct` count every local miss; `interaction_sensitivity` maps `seen_by_avs` to the share of
local misses passed; `ghosts` / `overestimate_pct`: accepted fused objects matching no vehicle.
"""

import numpy as np
import pyarrow as pa

from desim.fusion.decisions import Decision
from desim.fusion.records import Evaluation
from desim.geometry import box_distance_m, largest_sigma_m
from desim.truth.grading import SIGMA_TOLERANCE_M, TOLERANCE_M, best_match
from desim.truth.visibility import Visibility

DETECTIONS_SCHEMA = {
    "t_s": pa.float64(),
    "av": pa.string(),
    "target": pa.string(),
    "distance_m": pa.float64(),
    "occluded": pa.bool_(),
    "kind": pa.string(),
    "local_error_m": pa.float64(),
    "local_sigma_m": pa.float64(),
    "final_error_m": pa.float64(),
    "final_sigma_m": pa.float64(),
    "score": pa.float64(),
    "decision": pa.string(),
    "interaction_size": pa.int32(),
    "covering_avs": pa.int32(),
    "seen_by_avs": pa.int32(),
    "verdict": pa.string(),
}
HEALTH_SCHEMA = {
    "t_s": pa.float64(),
    "av": pa.string(),
    "bad_sensor": pa.bool_(),
    "local_objects": pa.int32(),
    "received_objects": pa.int32(),
    "fused_only": pa.int32(),
    "diverged": pa.int32(),
    "fn_events": pa.int32(),
}


def _pct(part: int, whole: int) -> float | None:
    return round(100.0 * part / whole, 3) if whole else None


class FnGrading:
    """put(Evaluation): grade one AV's evaluation; rows to `detections` and `health`."""

    def __init__(self, *, world, visibility: Visibility, range_m: float, detections, health):
        """`range_m`: the LIDAR range (perception.max_range_m): local misses are graded within it."""
        self.world, self.visibility, self.range_m = world, visibility, range_m
        self.detections, self.health = detections, health
        self.counts = dict.fromkeys(("fn_events", "fn_passed", "fn_covered", "fn_covered_passed"), 0)
        self.counts |= {"ghosts": 0, "accepted": 0}
        self.by_size: dict[int, list[int]] = {}

    def put(self, ev: Evaluation) -> None:
        w, row, own_xy = self.world, ev.row, ev.own_xy_m
        others = np.flatnonzero(np.arange(w.n) != row)
        dist = np.hypot(w.x_m[others] - own_xy[0], w.y_m[others] - own_xy[1])
        near = dist <= self.range_m
        truth = others[near]
        boxes = (
            np.column_stack((w.x_m[truth], w.y_m[truth])),
            w.heading_rad[truth],
            w.length_m[truth],
            w.width_m[truth],
        )
        local_err, local_sigma = best_match(
            box_distance_m(ev.local.xy_m, *boxes), largest_sigma_m(ev.local.cov_m2)
        )
        final_dist = box_distance_m(ev.final_xy_m, *boxes)
        final_err, final_sigma = best_match(final_dist, largest_sigma_m(ev.final_cov_m2))
        missed = local_err > TOLERANCE_M
        fn = missed | (local_sigma > SIGMA_TOLERANCE_M)
        passed = (final_err <= TOLERANCE_M) & (final_sigma <= SIGMA_TOLERANCE_M)
        self._count_ghosts(ev, others)
        nearest = np.argmin(final_dist, axis=0) if len(ev.final_xy_m) else np.zeros(len(truth), int)
        refs = np.array([c.ref_xy_m for c in ev.contributors]).reshape(-1, 2)
        seen = [self.visibility.seen_by(c.sender_id, c.t_s) for c in ev.contributors]
        covering = (
            np.hypot(w.x_m[truth][:, None] - refs[None, :, 0], w.y_m[truth][:, None] - refs[None, :, 1])
            <= self.range_m
        ).sum(axis=1)
        visible = self.visibility.visible(ev.av)
        for j in np.flatnonzero(fn):
            target = w.ids[truth[j]]
            seen_by = sum(target in s for s in seen)
            code = int(ev.decisions.code[nearest[j]]) if len(ev.final_xy_m) else -1
            self.detections.append(
                t_s=ev.t_s,
                av=ev.av,
                target=target,
                distance_m=float(dist[near][j]),
                occluded=target not in visible,
                kind="missed" if missed[j] else "uncertain",
                local_error_m=float(local_err[j]),
                local_sigma_m=float(local_sigma[j]),
                final_error_m=float(final_err[j]),
                final_sigma_m=float(final_sigma[j]),
                score=float(ev.decisions.score[nearest[j]]) if len(ev.final_xy_m) else np.nan,
                decision=Decision(code).name.lower() if code >= 0 else "none",
                interaction_size=ev.interaction_size,
                covering_avs=int(covering[j]),
                seen_by_avs=seen_by,
                verdict="passed" if passed[j] else "failed",
            )
            self._count_event(bool(passed[j]), seen_by)
        self._record_health(ev, int(fn.sum()))

    def _count_ghosts(self, ev: Evaluation, others: np.ndarray) -> None:
        """A ghost matches no vehicle at all: a point kept within range may be a vehicle whose centre is
        just beyond it, which the local-miss truth set leaves out."""
        w, accepted = self.world, ev.accepted
        every = (
            np.column_stack((w.x_m, w.y_m))[others],
            *(a[others] for a in (w.heading_rad, w.length_m, w.width_m)),
        )
        ghost = box_distance_m(ev.final_xy_m[accepted], *every).min(axis=1, initial=np.inf) > TOLERANCE_M
        self.counts["ghosts"] += int(ghost.sum())
        self.counts["accepted"] += len(accepted)

    def _count_event(self, passed: bool, seen_by: int) -> None:
        c = self.counts
        c["fn_events"] += 1
        c["fn_passed"] += int(passed)
        c["fn_covered"] += int(seen_by > 0)
        c["fn_covered_passed"] += int(passed and seen_by > 0)
        self.by_size.setdefault(seen_by, [0, 0])
        self.by_size[seen_by][0] += int(passed)
        self.by_size[seen_by][1] += 1

    def _record_health(self, ev: Evaluation, fn_events: int) -> None:
        code = ev.decisions.code
        self.health.append(
            t_s=ev.t_s,
            av=ev.av,
            bad_sensor=bool(self.world.bad_sensor[ev.row]),
            local_objects=ev.association.n_local,
            received_objects=len(ev.association.group_of_other),
            fused_only=int((code == Decision.FUSED_ONLY).sum()),
            diverged=int(
                ((code == Decision.DIVERGED_ACCEPT_FUSED) | (code == Decision.DIVERGED_KEEP_LOCAL)).sum()
            ),
            fn_events=fn_events,
        )

    def summary(self) -> dict[str, object]:
        """FN keys: `fn_*` and `success_pct` count covered events (thesis 3.2 step 4, 4.1.1, 5: an FN is
        judged where another AV's superframe covers the vehicle); `*_all` count every event."""
        c = self.counts
        return {
            "fn_events": c["fn_covered"],
            "fn_passed": c["fn_covered_passed"],
            "fn_failed": c["fn_covered"] - c["fn_covered_passed"],
            "success_pct": _pct(c["fn_covered_passed"], c["fn_covered"]),
            "fn_events_all": c["fn_events"],
            "fn_passed_all": c["fn_passed"],
            "success_all_pct": _pct(c["fn_passed"], c["fn_events"]),
            "ghosts": c["ghosts"],
            "overestimate_pct": _pct(c["ghosts"], c["accepted"]),
            "interaction_sensitivity": {
                str(k): round(p / n, 4) for k, (p, n) in sorted(self.by_size.items())
            },
            "fusion_evaluations": self.health.rows,
        }
