"""Case (c) of thesis §3.2 graded against SUMO: did the test's verdict keep the estimate that was right?

Every object an AV tested (its local map and the fused map both hold it) is about the real vehicle
nearest to either estimate (box distance, the AV itself excluded). An estimate is right when it lies
within grading.TOLERANCE_M of that vehicle's box. Truth classes: local right only, fused right only,
both, neither; decisions: converged (keep local), diverged and local kept (local variance lower),
diverged and fused accepted. The decision is right when the estimate it keeps is right.

Summary: `case_c_tests`, `case_c_converged_pct`, `case_c_decision_right_pct` (over tests where one
estimate is right) and `case_c_confusion` {truth: {decision: count}}. Table `case_c`: one row per test,
the two 1-D readings the test compared (range from the AV and its sigma), its score, decision and truth.
"""

import numpy as np
import pyarrow as pa

from desim.fusion.decisions import Decision
from desim.fusion.records import Evaluation
from desim.fusion.transform import to_range
from desim.geometry import framed_distance_m
from desim.truth.fn_events import percent
from desim.truth.grading import TOLERANCE_M, Neighbours, boxes, every_other

TRUTHS = ("local_right", "fused_right", "both_right", "neither_right")
DECISIONS = {
    Decision.CONVERGED: "converged",
    Decision.DIVERGED_KEEP_LOCAL: "kept_local",
    Decision.DIVERGED_ACCEPT_FUSED: "accepted_fused",
}
_COLUMN = np.full(len(Decision), -1)
_COLUMN[list(DECISIONS)] = np.arange(len(DECISIONS))
"""Decision code -> its column in DECISIONS (-1: not a case-c test)."""


CASE_C_SCHEMA = {
    "t_s": pa.float64(),
    "av": pa.string(),
    "target": pa.string(),
    "range_local_m": pa.float64(),
    "sigma_local_m": pa.float64(),
    "range_fused_m": pa.float64(),
    "sigma_fused_m": pa.float64(),
    "score": pa.float64(),
    "decision": pa.string(),
    "truth": pa.string(),
}


def truth_class(local_right: np.ndarray, fused_right: np.ndarray) -> np.ndarray:
    """Index into TRUTHS per test."""
    return np.where(local_right, np.where(fused_right, 2, 0), np.where(fused_right, 1, 3))


class CaseCGrading:
    """put(Evaluation): tally its case-c tests by truth class and decision; a row each to `table`."""

    def __init__(self, world, table):
        self.world, self.table = world, table
        self.confusion = np.zeros((len(TRUTHS), len(DECISIONS)), dtype=np.int64)

    def put(self, ev: Evaluation) -> None:
        code = ev.decisions.code
        tested = np.flatnonzero(_COLUMN[code] >= 0)
        w = self.world
        if not len(tested) or w.n < 2:
            return
        local_xy, fused_xy = ev.local.xy_m[tested], ev.fused_xy_m[tested]
        others, clear_m = Neighbours.of(w, ev.row, ev.own_xy_m, np.vstack((local_xy, fused_xy)), 0.0)
        near = boxes(w, others)
        local_d, fused_d = (framed_distance_m(xy, near) for xy in (local_xy, fused_xy))
        if (np.minimum(local_d, fused_d).min(axis=1, initial=np.inf) > clear_m).any():
            others = every_other(w, ev.row)  # the nearest may be one left out: all
            every = boxes(w, others)
            local_d, fused_d = (framed_distance_m(xy, every) for xy in (local_xy, fused_xy))
        vehicle = np.argmin(np.minimum(local_d, fused_d), axis=1)
        k = np.arange(len(tested))
        truth = truth_class(local_d[k, vehicle] <= TOLERANCE_M, fused_d[k, vehicle] <= TOLERANCE_M)
        column = _COLUMN[code[tested]]
        np.add.at(self.confusion, (truth, column), 1)
        self._record(ev, tested, others[vehicle], truth, column)

    def _record(self, ev: Evaluation, tested, target_rows, truth, column) -> None:
        local_m, local_var = to_range(ev.local.xy_m[tested], ev.local.cov_m2[tested], ev.own_xy_m)
        d, names = ev.decisions, np.array(list(DECISIONS.values()))
        self.table.extend(
            t_s=ev.t_s,
            av=ev.av,
            target=[self.world.ids[r] for r in target_rows],
            range_local_m=local_m,
            sigma_local_m=np.sqrt(local_var),
            range_fused_m=d.fused_mean[tested],
            sigma_fused_m=np.sqrt(d.fused_var[tested]),
            score=d.score[tested],
            decision=names[column],
            truth=np.array(TRUTHS)[truth],
        )

    def summary(self) -> dict[str, object]:
        c, names = self.confusion, list(DECISIONS.values())
        tests = int(c.sum())
        converged = int(c[:, names.index("converged")].sum())
        fused_col = names.index("accepted_fused")
        right = int(c[0, :].sum() - c[0, fused_col] + c[1, fused_col] + c[2, :].sum())
        decidable = int(c[:3].sum())
        return {
            "case_c_tests": tests,
            "case_c_converged_pct": percent(converged, tests),
            "case_c_decision_right_pct": percent(right, decidable),
            "case_c_confusion": {
                t: {d: int(c[i, j]) for j, d in enumerate(names)} for i, t in enumerate(TRUTHS)
            },
        }
