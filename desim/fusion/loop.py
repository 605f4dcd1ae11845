"""Cooperative fusion in the run: each AV, at its superframe time, fuses what reached it (thesis 3.2).

Received superframes (only those the radio delivered and accepted) are kept per AV, latest per sender.
Their estimates are at the superframe's time t_s (the sender predicts its tracks to it; an object's
age_s, the time since its last measurement, is already in that prediction). An AV evaluates
fusion.evaluation_delay_s after its superframe instant: received objects are predicted from t_s to now
(age compensation), those both agents can see are kept (within the LIDAR range of the receiver and of
the sender, thesis 4.1), associated with the local confirmed tracks (kNN, thesis 3.2.3), fused per
object (precision weighting) and decided by cases a/b/c with the chosen test (thesis 3.2, 3.2.4) on the
distance from the AV. The result (an Evaluation) goes to `out`, the grading (desim.truth.fn_events);
what the AV took from the fused map stays in `corrections` for its control loop.

A received object within fusion.self_gate_m of the receiver's own box when it was sent is the
receiver itself (other AVs track it; the AV knows its past poses) and is dropped: testing its sent
position against the pose then keeps the prediction errors out of the gate (an object without a
remembered pose is tested at now). Without sharing (fusion.enabled = false, the baseline) superframes
are still received, so the same events are graded, but nothing received is used.
"""

import numpy as np

from desim.config import FusionSection
from desim.fusion import Decision, Readings, associate, decide, fuse_2d, to_range
from desim.fusion.decisions import decide_combinatorial
from desim.fusion.received import OwnBoxes, Received, received_objects
from desim.fusion.records import Contributor, Correction, Evaluation
from desim.kernel.env import Kernel, Priority
from desim.world import World


class CooperativeFusion:
    """Handler of delivered superframes and of the superframe schedule (see the module docstring)."""

    def __init__(
        self,
        cfg: FusionSection,
        *,
        kernel: Kernel,
        world: World,
        local_maps,
        range_m: float,
        q_m2ps3: float,
        outs: tuple,
    ):
        """`local_maps`: the AVs' confirmed tracks (Perception.local_map); `range_m`: the LIDAR range;
        `q_m2ps3`: the tracker's process noise, used to predict received objects; `outs`: each takes every
        Evaluation, put(Evaluation), in order (the graders)."""
        self.cfg, self.kernel, self.world, self.local_maps = cfg, kernel, world, local_maps
        self.range_m, self.q_m2ps3, self.outs = range_m, q_m2ps3, outs
        self.inbox: dict[str, dict[str, tuple[float, object]]] = {}
        """AV -> sender -> (host arrival time, decoded superframe), the latest per sender."""
        self._inbox_pruned_s = 0.0
        self.own_boxes = OwnBoxes(cfg.window_s)
        self.corrections: dict[str, Correction] = {}
        """AV -> what it took from the fused map at its last evaluation."""
        self.self_health: dict[str, list[int]] = {}
        """AV -> [objects tested, tests diverged] in its own evaluations (sensor health, thesis 7)."""
        self.combinatorial_tests = 0
        """Case-c objects judged on contributor subsets (fusion.combinatorial)."""

    def on_superframe(self, receiver_id: str, message, t_s: float) -> None:
        """Radio subscription handler: keep the latest superframe of each sender. Once per fusion window
        the receivers and senders that left the road are dropped (neither is read again), so memory is
        bounded by the AVs on the road; the others keep their order (the evaluation reads senders in it)."""
        self.inbox.setdefault(receiver_id, {})[message.sender_id] = (t_s, message.decoded)
        if t_s - self._inbox_pruned_s >= self.cfg.window_s:
            present = self.world.index
            for receiver in [r for r in self.inbox if r not in present]:
                del self.inbox[receiver]
            for held in self.inbox.values():
                for sender in [s for s in held if s not in present]:
                    del held[sender]
            self._inbox_pruned_s = t_s

    def on_frame(self, now_s: float, rows: np.ndarray) -> None:
        """Sensing schedule handler: remember the boxes of the AVs whose LIDAR frame it is (the self gate
        looks the receiver up at the instants its senders measured it)."""
        self.own_boxes.remember(now_s, self.world, rows)

    def on_superframe_instant(self, now_s: float, rows: np.ndarray) -> None:
        """Superframe schedule handler: evaluate the AVs whose instant it is evaluation_delay_s later (rows
        are found again then)."""
        ids = [self.world.ids[r] for r in rows]

        def run(_event):
            t_s = self.kernel.now
            for vid in ids:
                row = self.world.index.get(vid)
                if row is not None:
                    self._evaluate(t_s, row)

        self.kernel.at(
            now_s + self.cfg.evaluation_delay_s, Priority.NORMAL, "fusion.evaluate"
        ).callbacks.append(run)

    def _received(self, vehicle_id: str, now_s: float, own_box_now: tuple) -> tuple[Received, tuple]:
        """Objects of the superframes the AV got within the window, predicted to now; those superframes."""
        fresh = [
            (sender, sf)
            for sender, (t_s, sf) in self.inbox.get(vehicle_id, {}).items()
            if now_s - t_s <= self.cfg.window_s and sender in self.world.index
        ]
        received = received_objects(
            fresh,
            now_s,
            q_m2ps3=self.q_m2ps3,
            own_poses=self.own_boxes.table(vehicle_id, own_box_now, now_s),
            own_box_now=own_box_now,
            self_gate_m=self.cfg.self_gate_m,
        )
        contributors = tuple(Contributor(s, sf.t_s, (sf.ref_x_m, sf.ref_y_m)) for s, sf in fresh)
        return received, contributors

    def _evaluate(self, now_s: float, row: int) -> None:
        w, vid = self.world, self.world.ids[row]
        own_xy = np.array([w.x_m[row], w.y_m[row]])
        local = self.local_maps.local_map(vid)
        own_box = (own_xy[None, :], *(a[row : row + 1] for a in (w.heading_rad, w.length_m, w.width_m)))
        received, contributors = self._received(vid, now_s, own_box)
        self._fuse(now_s, vid, row, own_xy, local, received, contributors)

    def _fuse(
        self, now_s: float, vid: str, row: int, own_xy, local, received: Received, contributors
    ) -> None:
        """The AV's evaluation of what it received (see the module docstring), to the graders."""
        # the region both agents can see (thesis 4.1), and not the receiver itself (an AV knows where it is)
        keep = (
            (np.hypot(*(received.xy_m - own_xy).T) <= self.range_m)
            & (np.hypot(*(received.xy_m - received.sensor_xy_m).T) <= self.range_m)
            & ~received.itself
        )
        if not self.cfg.enabled:  # the baseline: nothing received is used
            keep[:] = False
        r = received.select(keep)
        assoc = associate(
            local.xy_m,
            r.xy_m,
            local_cov=local.cov_m2,
            other_cov=r.cov_m2,
            metric=self.cfg.metric,
            sensor_xy=own_xy,
        )
        d, weight = self._decide(assoc, local, r, own_xy)
        self._record_self_health(vid, d)
        fused = self._fused_map(assoc, r, weight)
        final_xy, final_cov = self._final_map(assoc, d, local, fused)
        self._keep_corrections(now_s, vid, assoc, d, final_xy, r.vel_mps)
        evaluation = Evaluation(
            now_s,
            vid,
            row,
            own_xy,
            local,
            assoc,
            d,
            final_xy,
            final_cov,
            fused[0],
            contributors,
            len(set(r.sender)),
        )
        for out in self.outs:
            out.put(evaluation)

    def _decide(self, assoc, local, r: Received, own_xy: np.ndarray):
        """Cases a/b/c with the configured test, on the distance from the AV; the decisions and the
        contributors' weights (health weighting, combinatorial subsets) or None."""
        readings = Readings(*to_range(local.xy_m, local.cov_m2, own_xy), *to_range(r.xy_m, r.cov_m2, own_xy))
        weight = self._weights(r.sender) if self.cfg.health_weighted else None
        options = (
            {"tolerance": self.cfg.tolerance, "threshold": self.cfg.threshold}
            if self.cfg.test in ("mdt", "mdt_cdf")
            else {}
        )
        if self.cfg.tolerance_sigmas:
            options["tolerance_sigmas"] = self.cfg.tolerance_sigmas
        if self.cfg.combinatorial:
            d, weight = decide_combinatorial(
                assoc, readings, other_weight=weight, method=self.cfg.test, **options
            )
            self.combinatorial_tests += int(np.isfinite(d.score).sum())
            return d, weight
        d = decide(assoc, readings, other_weight=weight, method=self.cfg.test, **options)
        return d, weight

    def _record_self_health(self, vid: str, d) -> None:
        """Tests run and diverged in this AV's own evaluations (its sensor-health record, thesis 7)."""
        tested = int(np.isfinite(d.score).sum())
        diverged = int(
            (
                (d.code == Decision.DIVERGED_ACCEPT_FUSED.value)
                | (d.code == Decision.DIVERGED_KEEP_LOCAL.value)
            ).sum()
        )
        record = self.self_health.setdefault(vid, [0, 0])
        record[0] += tested
        record[1] += diverged

    def _weights(self, senders: np.ndarray) -> np.ndarray:
        """Health weight per received point: 1 - its sender's share of diverged tests, at least 0.1."""
        share = {s: (r[1] / r[0] if r[0] else 0.0) for s, r in self.self_health.items()}
        return np.array([max(1.0 - share.get(s, 0.0), 0.1) for s in senders], dtype=float)

    @staticmethod
    def _fused_map(assoc, r: Received, weight=None) -> tuple[np.ndarray, np.ndarray]:
        """The received points fused per object in 2-D, (g, 2) and (g, 2, 2); not finite where none was."""
        if not len(r.xy_m):
            return np.full((assoc.n_groups, 2), np.nan), np.full((assoc.n_groups, 2, 2), np.nan)
        f_xy, f_cov = fuse_2d(r.xy_m, r.cov_m2, assoc.group_of_other, assoc.n_groups, weight)
        return f_xy, f_cov

    @staticmethod
    def _final_map(assoc, d, local, fused: tuple[np.ndarray, np.ndarray]):
        """The AV's map after the decisions, in 2-D: local estimates, or the fused ones where accepted."""
        n_local = assoc.n_local
        f_xy, f_cov = fused
        xy = np.concatenate((local.xy_m, f_xy[n_local:]))
        cov = np.concatenate((local.cov_m2, f_cov[n_local:]))
        accept = np.flatnonzero(d.code == Decision.DIVERGED_ACCEPT_FUSED.value)
        xy[accept], cov[accept] = f_xy[accept], f_cov[accept]
        return xy, cov

    def _keep_corrections(self, now_s, vid, assoc, d, final_xy, r_vel) -> None:
        """The objects accepted from the fused map, with the mean velocity their senders reported."""
        took = np.flatnonzero(
            (d.code == Decision.FUSED_ONLY.value) | (d.code == Decision.DIVERGED_ACCEPT_FUSED.value)
        )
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

    def summary(self) -> dict[str, object]:
        return {"combinatorial_tests": self.combinatorial_tests}
