"""Cooperative fusion in the run: each AV, at its superframe time, fuses what reached it and is graded.

Received superframes (only those the radio layer delivered and accepted) are kept per AV, latest
per sender. Their estimates are at the superframe's time t_s (the sender predicts its tracks to it;
an object's age_s, the time since its last measurement, is already in that prediction). At
evaluation: predict them from t_s to now (age compensation), keep the points both agents can
see (thesis 4.1), associate them with the local confirmed tracks (kNN, thesis 3.2.3), fuse per
object (precision weighting) and decide cases a/b/c with the chosen test (thesis 3.2, 3.2.4) on the
distance from the AV. SUMO's truth then grades the evaluation (desim.truth.grading): FN events,
passed/failed, ghosts, interaction size; rows go to `detections`, per-AV counts to `health`.

A received object within fusion.self_gate_m of the receiver's own box when it was sent is the
receiver itself (other AVs track it; the AV knows its past poses) and is dropped: testing its sent
position against the pose then keeps the prediction errors out of the gate (an object without a
remembered pose is tested at now). A ghost is an accepted object more than the tolerance from every
vehicle's box. Summary: `fn_events`, `fn_passed`, `fn_failed`, `success_pct` count the local misses
some contributing AV's LIDAR saw (`seen_by_avs >= 1`, the thesis's FN events, desim.truth.grading);
`fn_events_all`, `fn_passed_all`, `success_all_pct` count every local miss;
`interaction_sensitivity` maps `seen_by_avs` to the share of local misses passed.
`interaction_size` (detections) stays the number of AVs that contributed points to the evaluation.
"""

import numpy as np
import pyarrow as pa

from desim.fusion import Decision, associate, decide, fuse_2d, predict_to, to_range
from desim.fusion.decisions import decide_combinatorial
from desim.fusion.records import Correction
from desim.kernel.env import Priority
from desim.truth import grading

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


def received_objects(sf, now_s: float, q_m2ps3: float, own_box_then, own_box_now, self_gate_m: float):
    """A received superframe's objects predicted from its time t_s to now_s (means, covariances), and
    whether each is the receiver itself: its sent position within self_gate_m of the receiver's box at
    t_s (`own_box_then`: xy (1,2), heading, length, width), or without that box, its predicted position
    within self_gate_m of the box now."""
    xy_m, cov_m2 = predict_to(sf.xy_m, sf.vel_mps, sf.cov_m2, now_s - sf.t_s, q_m2ps3)
    gap_m = grading.box_distance_m(*((sf.xy_m, *own_box_then) if own_box_then else (xy_m, *own_box_now)))
    return xy_m, cov_m2, gap_m[:, 0] <= self_gate_m


class CooperativeFusion:
    """Component of a run (needs Perception and RadioLayer before it)."""

    def __init__(self, ctx):
        self.cfg, self.world, self.kernel = ctx.config.fusion, ctx.world, ctx.kernel
        parts = {type(p).__name__: p for p in ctx.parts}
        self.perception, self.radio = parts.get("Perception"), parts.get("Radio")
        self.active = bool(self.perception and self.perception.enabled and self.radio and self.radio.enabled)
        self.detections = ctx.recorder.table("detections", DETECTIONS_SCHEMA)
        self.health = ctx.recorder.table("health", HEALTH_SCHEMA)
        self.inbox: dict[str, dict[str, tuple[float, object]]] = {}
        self.counts = {"fn_events": 0, "fn_passed": 0, "fn_covered": 0, "fn_covered_passed": 0, "ghosts": 0}
        self.counts["accepted"] = 0
        self._fresh_refs = np.zeros((0, 2))
        self._fresh_seen: list[set[str]] = []
        self._own_boxes: dict[int, tuple[dict[str, int], tuple]] = {}
        """Superframe instant (ms) -> (AV -> index, (xy, heading, length, width) of the AVs' boxes then)."""
        self.combinatorial_tests = 0  # case-c objects judged on contributor subsets (fusion.combinatorial)
        self.self_health: dict[str, list[int]] = {}  # AV -> [objects tested, tests diverged]
        self.by_size: dict[int, list[int]] = {}
        self.corrections: dict[str, Correction] = {}
        """AV -> what it took from the fused map at its last evaluation."""
        if self.active:
            if self.perception.cfg.bsm_labels:
                self.radio.subscribe("bsm", self.perception.receive_bsm)
            # without sharing (the baseline) superframes are still received, only to grade the same events
            self.radio.subscribe("superframe", self._receive)
            ctx.schedules.superframe.subscribe(self._evaluate)

    def _receive(self, receiver_id: str, message, t_s: float) -> None:
        self.inbox.setdefault(receiver_id, {})[message.sender_id] = (t_s, message.decoded)

    def _received(self, vehicle_id: str, now_s: float, own_box_now: tuple):
        """Points of the superframes an AV got within the window, predicted to now, with sender positions
        and whether each is the AV itself (see the module docstring)."""
        fresh = [
            (sender, sf)
            for sender, (t_s, sf) in self.inbox.get(vehicle_id, {}).items()
            if now_s - t_s <= self.cfg.window_s and sender in self.world.index
        ]
        xy, vel, cov = [np.zeros((0, 2))], [np.zeros((0, 2))], [np.zeros((0, 2, 2))]
        sensors, senders, itself = [np.zeros((0, 2))], [], [np.zeros(0, bool)]
        self._fresh_refs = np.array([[sf.ref_x_m, sf.ref_y_m] for _, sf in fresh]).reshape(-1, 2)
        self._fresh_seen = [self.perception.seen_by(sender, sf.t_s) for sender, sf in fresh]
        for sender, sf in fresh:
            p_xy, p_cov, is_self = received_objects(
                sf,
                now_s,
                self.cfg.q_m2ps3,
                self._own_box_at(vehicle_id, sf.t_s),
                own_box_now,
                self.cfg.self_gate_m,
            )
            itself.append(is_self)
            xy.append(p_xy)
            vel.append(sf.vel_mps)
            cov.append(p_cov)
            sensors.append(np.repeat([[sf.ref_x_m, sf.ref_y_m]], len(p_xy), axis=0))
            senders += [sender] * len(p_xy)
        return (
            np.concatenate(xy),
            np.concatenate(vel),
            np.concatenate(cov),
            np.concatenate(sensors),
            np.array(senders, dtype=object),
            np.concatenate(itself),
        )

    def _remember_own_boxes(self, now_s: float, rows: np.ndarray) -> None:
        """The AVs' boxes at this superframe instant, kept for the window (plus a second)."""
        w = self.world
        box = (
            np.column_stack((w.x_m[rows], w.y_m[rows])),
            w.heading_rad[rows],
            w.length_m[rows],
            w.width_m[rows],
        )
        self._own_boxes[round(now_s * 1000)] = ({w.ids[r]: i for i, r in enumerate(rows)}, box)
        horizon_ms = round((now_s - self.cfg.window_s - 1.0) * 1000)
        for t_ms in [t for t in self._own_boxes if t < horizon_ms]:
            del self._own_boxes[t_ms]

    def _own_box_at(self, vehicle_id: str, t_s: float) -> tuple | None:
        """(xy (1,2), heading, length, width) of an AV's box at a superframe instant, if remembered."""
        index, box = self._own_boxes.get(round(t_s * 1000), ({}, None))
        i = index.get(vehicle_id)
        return None if i is None else tuple(a[i : i + 1] for a in box)

    def _evaluate(self, now_s: float, rows: np.ndarray) -> None:
        """At the superframe instant: evaluate these AVs evaluation_delay_s later (rows found again then)."""
        ids = [self.world.ids[r] for r in rows]
        self._remember_own_boxes(now_s, rows)

        def run(_event):
            t_s = self.kernel.now
            for vid in ids:
                row = self.world.index.get(vid)
                if row is not None:
                    self._evaluate_one(t_s, row)

        self.kernel.at(
            now_s + self.cfg.evaluation_delay_s, Priority.NORMAL, "fusion.evaluate"
        ).callbacks.append(run)

    def _evaluate_one(self, now_s: float, row: int) -> None:
        w, vid = self.world, self.world.ids[row]
        own_xy = np.array([w.x_m[row], w.y_m[row]])
        local = self.perception.local_map(vid)
        own_box = (own_xy[None, :], *(a[row : row + 1] for a in (w.heading_rad, w.length_m, w.width_m)))
        r_xy, r_vel, r_cov, r_sensor, r_sender, r_self = self._received(vid, now_s, own_box)
        # the region both agents can see (thesis 4.1): within range of the receiver and of its sender;
        # and not the receiver itself (others track it; an AV knows where it is)
        keep = (
            (np.hypot(*(r_xy - own_xy).T) <= grading.RANGE_M)
            & (np.hypot(*(r_xy - r_sensor).T) <= grading.RANGE_M)
            & ~r_self
        )
        if not self.cfg.enabled:  # the baseline: nothing received is used
            keep[:] = False
        r_xy, r_vel, r_cov, r_sensor, r_sender = (
            r_xy[keep],
            r_vel[keep],
            r_cov[keep],
            r_sensor[keep],
            r_sender[keep],
        )
        assoc = associate(local.xy_m, r_xy, metric=self.cfg.metric, sensor_xy=own_xy)
        l_range, l_var = to_range(local.xy_m, local.cov_m2, own_xy)
        o_range, o_var = to_range(r_xy, r_cov, own_xy)
        weight = self._weights(r_sender) if self.cfg.health_weighted else None
        options = (
            {"tolerance": self.cfg.tolerance, "threshold": self.cfg.threshold}
            if self.cfg.test == "mdt"
            else {}
        )
        if self.cfg.combinatorial:
            d, weight = decide_combinatorial(
                assoc, l_range, l_var, o_range, o_var, weight, self.cfg.test, **options
            )
            self.combinatorial_tests += int(np.isfinite(d.score).sum())
        else:
            d = decide(
                assoc, l_range, l_var, o_range, o_var, other_weight=weight, method=self.cfg.test, **options
            )
        self._record_self_health(vid, d)
        final_xy, final_cov = self._final_map(assoc, d, local, r_xy, r_cov, weight)
        self._keep_corrections(now_s, vid, assoc, d, final_xy, r_vel)
        self._grade(now_s, row, vid, own_xy, local, assoc, d, final_xy, final_cov, len(set(r_sender)))

    def _record_self_health(self, vid: str, d) -> None:
        """Tests run and diverged in this AV's own evaluations (its sensor-health record, thesis 7)."""
        tested = int(np.isfinite(d.score).sum())
        diverged = int(
            ((d.code == Decision.DIVERGED_ACCEPT_FUSED) | (d.code == Decision.DIVERGED_KEEP_LOCAL)).sum()
        )
        record = self.self_health.setdefault(vid, [0, 0])
        record[0] += tested
        record[1] += diverged

    def _weights(self, senders: np.ndarray) -> np.ndarray:
        """Health weight per received point: 1 - its sender's share of diverged tests, at least 0.1."""
        share = {s: (r[1] / r[0] if r[0] else 0.0) for s, r in self.self_health.items()}
        return np.array([max(1.0 - share.get(s, 0.0), 0.1) for s in senders], dtype=float)

    def _final_map(self, assoc, d, local, r_xy, r_cov, weight=None):
        """The AV's map after the decisions, in 2-D: local estimates, or the fused ones where accepted."""
        n_local = assoc.n_local
        if len(r_xy):
            f_xy, f_cov = fuse_2d(r_xy, r_cov, assoc.group_of_other, assoc.n_groups, weight)
        else:
            f_xy, f_cov = np.zeros((assoc.n_groups, 2)), np.zeros((assoc.n_groups, 2, 2))
        xy = np.concatenate((local.xy_m, f_xy[n_local:]))
        cov = np.concatenate((local.cov_m2, f_cov[n_local:]))
        accept = np.flatnonzero(d.code == Decision.DIVERGED_ACCEPT_FUSED)
        xy[accept], cov[accept] = f_xy[accept], f_cov[accept]
        return xy, cov

    def _keep_corrections(self, now_s, vid, assoc, d, final_xy, r_vel) -> None:
        """The objects accepted from the fused map, with the mean velocity their senders reported."""
        took = np.flatnonzero((d.code == Decision.FUSED_ONLY) | (d.code == Decision.DIVERGED_ACCEPT_FUSED))
        counts = np.bincount(assoc.group_of_other, minlength=assoc.n_groups)[took]
        vel = (
            np.column_stack(
                [
                    np.bincount(assoc.group_of_other, r_vel[:, k], minlength=assoc.n_groups)[took]
                    for k in (0, 1)
                ]
            )
            / np.maximum(counts, 1)[:, None]
        )
        self.corrections[vid] = Correction(now_s, final_xy[took], vel.reshape(-1, 2))

    def _grade(self, now_s, row, vid, own_xy, local, assoc, d, final_xy, final_cov, interaction_size) -> None:
        w = self.world
        others = np.flatnonzero(np.arange(w.n) != row)
        dist = np.hypot(w.x_m[others] - own_xy[0], w.y_m[others] - own_xy[1])
        truth = others[dist <= grading.RANGE_M]
        boxes = (
            np.column_stack((w.x_m[truth], w.y_m[truth])),
            w.heading_rad[truth],
            w.length_m[truth],
            w.width_m[truth],
        )
        local_err, local_sigma = grading.best_match(
            grading.box_distance_m(local.xy_m, *boxes), grading.largest_sigma_m(local.cov_m2)
        )
        final_dist = grading.box_distance_m(final_xy, *boxes)
        final_err, final_sigma = grading.best_match(final_dist, grading.largest_sigma_m(final_cov))
        missed = local_err > grading.TOLERANCE_M
        fn = missed | (local_sigma > grading.SIGMA_TOLERANCE_M)
        passed = (final_err <= grading.TOLERANCE_M) & (final_sigma <= grading.SIGMA_TOLERANCE_M)
        accepted = np.flatnonzero(
            (d.code == Decision.FUSED_ONLY) | (d.code == Decision.DIVERGED_ACCEPT_FUSED)
        )
        # a ghost matches no vehicle at all: a point kept within range may be a vehicle whose centre is
        # just beyond it, which the FN truth set leaves out
        every = (
            np.column_stack((w.x_m, w.y_m))[others],
            *(a[others] for a in (w.heading_rad, w.length_m, w.width_m)),
        )
        ghost = (
            grading.box_distance_m(final_xy[accepted], *every).min(axis=1, initial=np.inf)
            > grading.TOLERANCE_M
        )
        self.counts["ghosts"] += int(ghost.sum())
        self.counts["accepted"] += len(accepted)
        visible = self.perception.visible(vid)
        nearest = np.argmin(final_dist, axis=0) if len(final_xy) else np.zeros(len(truth), int)
        refs = self._fresh_refs  # superframes that reached the AV: their senders' positions
        covering = (
            np.hypot(w.x_m[truth][:, None] - refs[None, :, 0], w.y_m[truth][:, None] - refs[None, :, 1])
            <= grading.RANGE_M
        ).sum(axis=1)
        for j in np.flatnonzero(fn):
            target = w.ids[truth[j]]
            seen_by = sum(target in seen for seen in self._fresh_seen)
            verdict = "passed" if passed[j] else "failed"
            code = int(d.code[nearest[j]]) if len(final_xy) else -1
            self.detections.append(
                t_s=now_s,
                av=vid,
                target=target,
                distance_m=float(dist[dist <= grading.RANGE_M][j]),
                occluded=target not in visible,
                kind="missed" if missed[j] else "uncertain",
                local_error_m=float(local_err[j]),
                local_sigma_m=float(local_sigma[j]),
                final_error_m=float(final_err[j]),
                final_sigma_m=float(final_sigma[j]),
                score=float(d.score[nearest[j]]) if len(final_xy) else np.nan,
                decision=Decision(code).name.lower() if code >= 0 else "none",
                interaction_size=interaction_size,
                covering_avs=int(covering[j]),
                seen_by_avs=seen_by,
                verdict=verdict,
            )
            self.counts["fn_events"] += 1
            self.counts["fn_passed"] += int(passed[j])
            self.counts["fn_covered"] += int(seen_by > 0)
            self.counts["fn_covered_passed"] += int(passed[j] and seen_by > 0)
            self.by_size.setdefault(seen_by, [0, 0])
            self.by_size[seen_by][0] += int(passed[j])
            self.by_size[seen_by][1] += 1
        self.health.append(
            t_s=now_s,
            av=vid,
            bad_sensor=bool(w.bad_sensor[row]),
            local_objects=assoc.n_local,
            received_objects=len(assoc.group_of_other),
            fused_only=int((d.code == Decision.FUSED_ONLY).sum()),
            diverged=int(
                ((d.code == Decision.DIVERGED_ACCEPT_FUSED) | (d.code == Decision.DIVERGED_KEEP_LOCAL)).sum()
            ),
            fn_events=int(fn.sum()),
        )

    def summary(self) -> dict[str, object]:
        """FN keys: `fn_*` and `success_pct` count covered events (thesis 3.2 step 4, 4.1.1, 5: an FN is
        judged where another AV's superframe covers the vehicle); `*_all` count every event."""
        c = self.counts

        def pct(part, whole):
            return round(100.0 * part / whole, 3) if whole else None

        return {
            "fn_events": c["fn_covered"],
            "fn_passed": c["fn_covered_passed"],
            "fn_failed": c["fn_covered"] - c["fn_covered_passed"],
            "success_pct": pct(c["fn_covered_passed"], c["fn_covered"]),
            "fn_events_all": c["fn_events"],
            "fn_passed_all": c["fn_passed"],
            "success_all_pct": pct(c["fn_passed"], c["fn_events"]),
            "ghosts": c["ghosts"],
            "overestimate_pct": round(100.0 * c["ghosts"] / c["accepted"], 3) if c["accepted"] else None,
            "interaction_sensitivity": {
                str(k): round(p / n, 4) for k, (p, n) in sorted(self.by_size.items())
            },
            "fusion_evaluations": self.health.rows,
            "combinatorial_tests": self.combinatorial_tests,
        }
