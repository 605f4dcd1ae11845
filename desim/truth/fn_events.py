"""Grading of every fusion evaluation against SUMO's truth (rules in desim.truth.grading): the
`detections` table (every local miss with its verdict), the `health` table (one row per evaluation) and
the FN keys of summary.json. Fusion never sees truth; this component reads what fusion decided (an
Evaluation) next to the World and what each LIDAR really hit (desim.truth.visibility).

Estimates and vehicles are paired one to one within the gate (desim.truth.grading.assign), the AV's local
map and its final map each against every other vehicle. A `detections` row describes, for its local and its
final map, the estimate assigned to the vehicle, or the nearest one where none is (`decision` and `score`
are the final one's).

Summary: `fn_events`, `fn_passed`, `fn_failed`, `success_pct` count the local misses some contributing
AV's LIDAR saw (`seen_by_avs >= 1`, the thesis's FN events); `fn_events_bad_sensor`,
`fn_passed_bad_sensor`, `fn_failed_bad_sensor`, `success_bad_sensor_pct` those of them graded at AVs
with a bad sensor; `fn_events_all`, `fn_passed_all`, `success_all_pct` count every local miss;
`interaction_sensitivity` maps `seen_by_avs` to the share of local misses passed; `ghosts` /
`overestimate_pct`: accepted fused objects no vehicle takes in the assignment, `ghosts_near_vehicle` those
of them within the gate of a vehicle that took another estimate.
"""

import numpy as np
import pyarrow as pa

from desim.fusion.decisions import Decision
from desim.fusion.records import Evaluation
from desim.geometry import framed_distance_m, largest_sigma_m
from desim.truth import grading_core
from desim.truth.grading import (
    SIGMA_TOLERANCE_M,
    TOLERANCE_M,
    Assignment,
    Neighbours,
    assign,
    boxes,
    every_other,
)
from desim.truth.visibility import Visibility

DETECTIONS_SCHEMA = {
    "t_s": pa.float64(),
    "av": pa.string(),
    "bad_sensor": pa.bool_(),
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
GHOSTS_SCHEMA = {
    "t_s": pa.float64(),
    "av": pa.string(),
    "x_m": pa.float64(),
    "y_m": pa.float64(),
    "sigma_m": pa.float64(),
    "nearest_m": pa.float64(),
    "near_vehicle": pa.bool_(),
}
"""One row per ghost (an accepted fused object no vehicle takes): where it was put, its largest sigma, the
distance to the nearest vehicle's box, and whether that is within the matching gate (a duplicate)."""


_DECISION_NAMES = {int(d): d.name.lower() for d in Decision}
"""A decision code's `detections` name ("none" where no estimate is shown)."""


def percent(part: int, whole: int) -> float | None:
    """100 part / whole to 3 decimals, None without a whole (a summary share of nothing)."""
    return round(100.0 * part / whole, 3) if whole else None


class FnGrading:
    """put(Evaluation): grade one AV's evaluation; rows to `detections` and `health`."""

    def __init__(self, *, world, visibility: Visibility, range_m: float, detections, health, ghosts):
        """`range_m`: the LIDAR range (perception.max_range_m): local misses are graded within it;
        `detections`, `health`, `ghosts`: the recorder's tables (DETECTIONS_, HEALTH_, GHOSTS_SCHEMA)."""
        self.world, self.visibility, self.range_m = world, visibility, range_m
        self.detections, self.health, self.ghosts = detections, health, ghosts
        self.counts = dict.fromkeys(("fn_events", "fn_passed", "fn_covered", "fn_covered_passed"), 0)
        self.counts |= {"fn_covered_bad": 0, "fn_covered_passed_bad": 0}
        self.counts |= {"ghosts": 0, "ghosts_near": 0, "accepted": 0}
        self.by_size: dict[int, list[int]] = {}

    def put(self, ev: Evaluation) -> None:
        """Grade one evaluation: its local and final maps each assigned against every other vehicle, the
        local misses within range recorded and counted."""
        w = self.world
        neighbours = Neighbours.of(
            w, ev.row, ev.own_xy_m, np.vstack((ev.local.xy_m, ev.final_xy_m)), self.range_m
        )
        others = neighbours.rows  # the others beyond are beyond every estimate's gate: they take no pair
        near_boxes = boxes(w, others)
        local_dist = framed_distance_m(ev.local.xy_m, near_boxes)
        final_dist = framed_distance_m(ev.final_xy_m, near_boxes)
        local_sigma, final_sigma = largest_sigma_m(ev.local.cov_m2), largest_sigma_m(ev.final_cov_m2)
        local, final = assign(local_dist, local_sigma), assign(final_dist, final_sigma)
        self._count_ghosts(ev, final, final_dist, neighbours.clear_m)
        own_x_m, own_y_m = (float(v) for v in ev.own_xy_m)
        dist, rows, missed, passed = grading_core.local_misses(
            w.x_m, w.y_m, others, own_x_m, own_y_m, self.range_m, SIGMA_TOLERANCE_M,
            (local.estimate, local.sigma_m), (final.estimate, final.sigma_m),
        )  # fmt: skip
        # rows: columns of the local misses in `boxes`
        _, local_err, local_sig = grading_core.reported_at(local.estimate, local_dist, local_sigma, rows)
        shown, final_err, final_sig = grading_core.reported_at(final.estimate, final_dist, final_sigma, rows)
        targets = [w.ids[i] for i in others[rows].tolist()]
        seen_by, covering = self._coverage(ev, targets, others[rows])
        visible, bad = self.visibility.visible(ev.av), bool(w.bad_sensor[ev.row])
        if targets:
            shown_ok = shown >= 0
            code = np.full(len(targets), -1)
            code[shown_ok] = ev.decisions.code[shown[shown_ok]]
            score = np.full(len(targets), np.nan)
            score[shown_ok] = ev.decisions.score[shown[shown_ok]]
            passed_k = passed.tolist()
            self.detections.extend(
                t_s=ev.t_s,
                av=ev.av,
                bad_sensor=bad,
                target=targets,
                distance_m=dist[rows],
                occluded=[target not in visible for target in targets],
                kind=["missed" if m else "uncertain" for m in missed.tolist()],
                local_error_m=local_err,
                local_sigma_m=local_sig,
                final_error_m=final_err,
                final_sigma_m=final_sig,
                score=score,
                decision=[_DECISION_NAMES.get(c, "none") for c in code.tolist()],
                interaction_size=ev.interaction_size,
                covering_avs=covering,
                seen_by_avs=seen_by,
                verdict=["passed" if p else "failed" for p in passed_k],
            )
            for p, seen in zip(passed_k, seen_by, strict=True):
                self._count_event(p, seen, bad)
        self._record_health(ev, len(rows))

    def _coverage(self, ev: Evaluation, targets: list[str], rows: np.ndarray) -> tuple[list[int], np.ndarray]:
        """Per vehicle (World rows): the contributors whose LIDAR hit it in their superframe's frame
        (`seen_by_avs`), and those whose reference position is within range of it (`covering_avs`)."""
        w = self.world
        wanted, seen_by = set(targets), dict.fromkeys(targets, 0)
        for c in ev.contributors:  # each contributor's set holds a vehicle once
            for t in wanted.intersection(self.visibility.seen_by(c.sender_id, c.t_s)):
                seen_by[t] += 1
        refs = np.array([c.ref_xy_m for c in ev.contributors]).reshape(-1, 2)
        gap_m = np.hypot(w.x_m[rows][:, None] - refs[None, :, 0], w.y_m[rows][:, None] - refs[None, :, 1])
        return [seen_by[t] for t in targets], (gap_m <= self.range_m).sum(axis=1)

    def _count_ghosts(
        self, ev: Evaluation, final: Assignment, final_dist: np.ndarray, clear_m: float
    ) -> None:
        """A ghost is an accepted object no vehicle takes in the one-to-one assignment of the AV's whole
        map against every other vehicle (also one whose centre is just beyond range). `ghosts_near_vehicle`:
        those within the gate of a vehicle that took another estimate (a duplicate of a tracked vehicle, a
        point between two neighbours); the rest have no vehicle within the gate (the thesis's ghost, 5:
        "no existence of any obstacle within the predicted distance")."""
        accepted = ev.accepted
        ghost = accepted[~final.assigned[accepted]]
        nearest_m = final_dist[ghost].min(axis=1, initial=np.inf)
        far = nearest_m > clear_m  # a vehicle left out of final_dist may be nearer: measure them all
        if far.any():
            every = boxes(self.world, every_other(self.world, ev.row))
            nearest_m[far] = framed_distance_m(ev.final_xy_m[ghost[far]], every).min(axis=1, initial=np.inf)
        self.counts["ghosts"] += len(ghost)
        self.counts["ghosts_near"] += int((nearest_m <= TOLERANCE_M).sum())
        self.counts["accepted"] += len(accepted)
        if len(ghost):
            self.ghosts.extend(
                t_s=ev.t_s,
                av=ev.av,
                x_m=ev.final_xy_m[ghost, 0],
                y_m=ev.final_xy_m[ghost, 1],
                sigma_m=largest_sigma_m(ev.final_cov_m2[ghost]),
                nearest_m=nearest_m,
                near_vehicle=nearest_m <= TOLERANCE_M,
            )

    def _count_event(self, passed: bool, seen_by: int, bad_sensor: bool) -> None:
        c, covered = self.counts, seen_by > 0
        c["fn_events"] += 1
        c["fn_passed"] += int(passed)
        c["fn_covered"] += int(covered)
        c["fn_covered_passed"] += int(passed and covered)
        c["fn_covered_bad"] += int(covered and bad_sensor)
        c["fn_covered_passed_bad"] += int(passed and covered and bad_sensor)
        self.by_size.setdefault(seen_by, [0, 0])
        self.by_size[seen_by][0] += int(passed)
        self.by_size[seen_by][1] += 1

    def _record_health(self, ev: Evaluation, fn_events: int) -> None:
        decided = np.bincount(np.asarray(ev.decisions.code, np.int64), minlength=len(Decision)).tolist()
        self.health.append(
            t_s=ev.t_s,
            av=ev.av,
            bad_sensor=bool(self.world.bad_sensor[ev.row]),
            local_objects=ev.association.n_local,
            received_objects=len(ev.association.group_of_other),
            fused_only=decided[Decision.FUSED_ONLY],
            diverged=decided[Decision.DIVERGED_ACCEPT_FUSED] + decided[Decision.DIVERGED_KEEP_LOCAL],
            fn_events=fn_events,
        )

    def summary(self) -> dict[str, object]:
        """FN keys: `fn_*` and `success_pct` count covered events (thesis 3.2 step 4, 4.1.1, 5: an FN is
        judged where another AV's superframe covers the vehicle), `*_bad_sensor` those of AVs with a bad
        sensor; `*_all` count every event."""
        c = self.counts
        return {
            "fn_events": c["fn_covered"],
            "fn_passed": c["fn_covered_passed"],
            "fn_failed": c["fn_covered"] - c["fn_covered_passed"],
            "success_pct": percent(c["fn_covered_passed"], c["fn_covered"]),
            "fn_events_bad_sensor": c["fn_covered_bad"],
            "fn_passed_bad_sensor": c["fn_covered_passed_bad"],
            "fn_failed_bad_sensor": c["fn_covered_bad"] - c["fn_covered_passed_bad"],
            "success_bad_sensor_pct": percent(c["fn_covered_passed_bad"], c["fn_covered_bad"]),
            "fn_events_all": c["fn_events"],
            "fn_passed_all": c["fn_passed"],
            "success_all_pct": percent(c["fn_passed"], c["fn_events"]),
            "ghosts": c["ghosts"],
            "ghosts_near_vehicle": c["ghosts_near"],
            "overestimate_pct": percent(c["ghosts"], c["accepted"]),
            "interaction_sensitivity": {
                str(k): round(p / n, 4) for k, (p, n) in sorted(self.by_size.items())
            },
            "fusion_evaluations": self.health.rows,
        }
