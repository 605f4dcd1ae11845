"""What the local agent believes after comparing its map with the fused one (thesis §3.2 cases a/b/c),
and the combinatorial comparison the thesis proposes against a majority of bad contributors (§7).

Estimates are 1-D Gaussians (mean, variance) of the state the thesis tests, the distance to the
obstacle (§3.2.2; `desim.fusion.transform.to_range` projects 2-D estimates onto it).
"""

from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from desim.fusion.association import Association
from desim.fusion.gaussian import fuse_1d
from desim.fusion.mdt import AGREEMENT_SIGN, check_method, compare

MAX_CONTRIBUTORS = 4  # project default: 2^4 - 1 = 15 subsets per object


class Decision(IntEnum):
    """Outcome per object (thesis §3.2). Array code compares codes with a member's `.value`: numpy takes
    an IntEnum member through a slow conversion (2.25 us a comparison of 25 codes, 0.46 with the int)."""

    FUSED_ONLY = 0  # case a: only the fused map has it, a local false negative: accept fused
    LOCAL_ONLY = 1  # case b: only the local map has it: keep local (cautious overestimate)
    CONVERGED = 2  # case c, the test converges: keep local
    DIVERGED_KEEP_LOCAL = 3  # case c, fails, local variance <= fused: keep local
    DIVERGED_ACCEPT_FUSED = 4  # case c, fails, fused variance lower: local false negative, accept fused


@dataclass(frozen=True)
class Decisions:
    """Per object: rows 0..n_local-1 are the local objects in order, the rest the fused-only ones."""

    code: np.ndarray  # (g,) Decision
    mean: np.ndarray  # (g,) accepted estimate
    var: np.ndarray
    fused_mean: np.ndarray  # (g,) fusion of the received points, nan where none
    fused_var: np.ndarray  # inf where none
    score: np.ndarray  # (g,) test statistic, nan where not tested (cases a, b)


class Readings(NamedTuple):
    """The 1-D estimates a decision compares (thesis §3.2.2: the distance to the obstacle): the (n,) local
    means and variances and the (m,) received ones."""

    local_mean: object
    local_var: object
    other_mean: object
    other_var: object


def decide(
    assoc: Association, readings: Readings, *, other_weight=None, method="mdt", **options
) -> Decisions:
    """Cases a/b/c of thesis §3.2 for every object, the received points fused per object first (§3.2.3).

    c: the test `method` (options go to it) converges -> keep local; fails -> the lower-variance one,
    local on a tie (thesis §3.2: better to overestimate). a: accept fused; b: keep local.
    `other_weight`: health weights (§7).
    """
    check_method(method)
    local_mean, local_var, other_mean, other_var = readings
    local_mean = np.asarray(local_mean, dtype=float).reshape(-1)
    local_var = np.asarray(local_var, dtype=float).reshape(-1)
    if local_mean.shape != (assoc.n_local,) or local_var.shape != (assoc.n_local,):
        raise ValueError(f"local_mean and local_var must hold the association's {assoc.n_local} local points")
    fused_mean, fused_var = fuse_1d(other_mean, other_var, assoc.group_of_other, assoc.n_groups, other_weight)
    is_local = np.arange(assoc.n_groups) < assoc.n_local
    tested = np.flatnonzero(is_local & np.isfinite(fused_var))
    score = np.full(assoc.n_groups, np.nan)
    converged = np.zeros(assoc.n_groups, dtype=bool)
    if len(tested):
        statistic, ok = compare(
            method,
            local_mean[tested],
            np.sqrt(local_var[tested]),
            fused_mean[tested],
            np.sqrt(fused_var[tested]),
            **options,
        )
        score[tested], converged[tested] = statistic, ok
    mean = np.concatenate((local_mean, fused_mean[assoc.n_local :]))
    var = np.concatenate((local_var, fused_var[assoc.n_local :]))
    code = np.where(is_local, Decision.LOCAL_ONLY.value, Decision.FUSED_ONLY.value)
    fused_better = fused_var[tested] < var[tested]
    code[tested] = np.where(
        converged[tested],
        Decision.CONVERGED.value,
        np.where(fused_better, Decision.DIVERGED_ACCEPT_FUSED.value, Decision.DIVERGED_KEEP_LOCAL.value),
    )
    accept = tested[~converged[tested] & fused_better]
    mean[accept], var[accept] = fused_mean[accept], fused_var[accept]
    return Decisions(code, mean, var, fused_mean, fused_var, score)


@dataclass(frozen=True)
class Combination:
    """The contributor subset whose fusion agrees best with the local reading, per object."""

    subset: np.ndarray  # (n, k) bool: members of the chosen subset (all False: no contributor)
    mean: np.ndarray  # (n,) fusion of the chosen subset, nan where none
    var: np.ndarray  # inf where none
    score: np.ndarray  # (n,) test statistic of local vs that fusion, nan where none
    converged: np.ndarray  # (n,) bool


def _subsets(k: int) -> np.ndarray:
    """All 2^k - 1 non-empty subsets of k contributors as a (2^k - 1, k) bool matrix."""
    masks = np.arange(1, 2**k)
    return (masks[:, None] >> np.arange(k)) & 1 == 1


def combinatorial_compare(
    local_mean,
    local_var,
    contrib_mean,
    contrib_var,
    *,
    contrib_weight=None,
    method="mdt",
    max_contributors: int = MAX_CONTRIBUTORS,
    **options,
) -> Combination:
    """Compare local with the fusion of every subset of contributors; keep the best (thesis §7).

    Rather than fuse everyone, which a majority of bad sensors drags off the truth, each of the
    2^k - 1 subsets is fused (precision-weighted, §3.2.3) and tested against the local reading;
    the subset that agrees best wins, ties to the larger subset, then to the lower fused variance.
    Inputs (n,) local and (n, k) contributors; an infinite variance marks an absent contributor
    (thesis §4.1.1). The local reading is the reference: this resists bad contributors, not a bad
    local sensor.
    """
    lm = np.asarray(local_mean, dtype=float).reshape(-1)
    ls = np.sqrt(np.asarray(local_var, dtype=float).reshape(-1))
    cm = np.asarray(contrib_mean, dtype=float).reshape(len(lm), -1)
    cv = np.asarray(contrib_var, dtype=float).reshape(cm.shape)
    k = cm.shape[1]
    if not 1 <= k <= max_contributors:
        raise ValueError(
            f"need 1..max_contributors={max_contributors} contributors (2^k - 1 subsets), got {k}"
        )
    check_method(method)
    w = np.ones(cm.shape) if contrib_weight is None else np.broadcast_to(contrib_weight, cm.shape)
    if not (np.isfinite(w) & (w >= 0)).all():
        raise ValueError("health weights must be finite and >= 0")
    info = np.where(np.isfinite(cv), w / cv, 0.0)
    members = _subsets(k).astype(float)
    info_sum = info @ members.T  # (n, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        var_s = 1.0 / info_sum
        mean_s = var_s * (np.where(info > 0, info * cm, 0.0) @ members.T)
    valid = ~((members[None, :, :] > 0) & (info[:, None, :] <= 0)).any(axis=2)  # every member present
    rows, cols = np.nonzero(valid)
    statistic = np.full(valid.shape, np.nan)
    converged = np.zeros(valid.shape, dtype=bool)
    if len(rows):
        statistic[rows, cols], converged[rows, cols] = compare(
            method, lm[rows], ls[rows], mean_s[rows, cols], np.sqrt(var_s[rows, cols]), **options
        )
    pick = _best_subset(AGREEMENT_SIGN[method] * statistic, valid, members.sum(axis=1), var_s)
    found = valid.any(axis=1)
    r = np.arange(len(lm))
    return Combination(
        subset=(members[pick] > 0) & found[:, None],
        mean=np.where(found, mean_s[r, pick], np.nan),
        var=np.where(found, var_s[r, pick], np.inf),
        score=np.where(found, statistic[r, pick], np.nan),
        converged=converged[r, pick] & found,
    )


def _best_subset(agreement: np.ndarray, valid: np.ndarray, size: np.ndarray, var_s: np.ndarray) -> np.ndarray:
    """Per row, the subset that agrees best (higher is better), ties to the larger subset, then to the
    lower fused variance; (n, S) inputs, size (S,)."""
    agreement = np.where(valid, agreement, -np.inf)
    best = agreement == agreement.max(axis=1, keepdims=True)
    size = size[None, :]
    best &= size == np.where(best, size, -1).max(axis=1, keepdims=True)
    return np.argmin(np.where(best & valid, var_s, np.inf), axis=1)


def decide_combinatorial(
    assoc: Association,
    readings: Readings,
    *,
    other_weight=None,
    method="mdt",
    max_contributors: int = MAX_CONTRIBUTORS,
    **options,
) -> tuple[Decisions, np.ndarray]:
    """`decide` with case c judged on the best subset of contributors (`combinatorial_compare`, thesis §7).

    Cases a and b as in `decide`. For each local object with contributors, its (at most
    `max_contributors`, lowest variance first) received points are the contributors; the subset that
    agrees best with the local reading is compared: converges -> keep local; else the lower-variance
    of local and that subset's fusion. Returns the decisions and a weight per received point (its
    health weight, 0 where it is outside its object's chosen subset) for fusing the 2-D map the same way.
    """
    base = decide(assoc, readings, other_weight=other_weight, method=method, **options)
    local_mean, local_var, other_mean, other_var = readings
    lm, lv = np.asarray(local_mean, float).reshape(-1), np.asarray(local_var, float).reshape(-1)
    om, ov = np.asarray(other_mean, float).reshape(-1), np.asarray(other_var, float).reshape(-1)
    g = assoc.group_of_other
    w = np.ones(len(g)) if other_weight is None else np.broadcast_to(np.asarray(other_weight, float), g.shape)
    point_weight = w.copy()
    on_local = np.flatnonzero(g < assoc.n_local)
    if not len(on_local):
        return base, point_weight
    order = on_local[np.lexsort((ov[on_local], g[on_local]))]  # by object, lowest variance first
    objects, first, count = np.unique(g[order], return_index=True, return_counts=True)
    rank = np.arange(len(order)) - np.repeat(first, count)
    slot = rank < max_contributors
    point_weight[order[~slot]] = 0.0
    order, rank = order[slot], rank[slot]
    row = np.searchsorted(objects, g[order])
    k = int(rank.max()) + 1
    cm, cv, cw = np.zeros((len(objects), k)), np.full((len(objects), k), np.inf), np.ones((len(objects), k))
    cm[row, rank], cv[row, rank], cw[row, rank] = om[order], ov[order], w[order]
    comb = combinatorial_compare(
        lm[objects],
        lv[objects],
        cm,
        cv,
        contrib_weight=cw,
        method=method,
        max_contributors=max_contributors,
        **options,
    )
    point_weight[order] *= comb.subset[row, rank]
    return _with_combination(base, objects, comb, lm, lv), point_weight


def _with_combination(base: Decisions, objects: np.ndarray, comb: Combination, lm, lv) -> Decisions:
    """`base` with case c of `objects` decided on their best subsets (`comb`)."""
    better = comb.var < lv[objects]
    code, mean, var = base.code.copy(), base.mean.copy(), base.var.copy()
    mean[objects], var[objects] = lm[objects], lv[objects]
    code[objects] = np.where(
        comb.converged,
        Decision.CONVERGED.value,
        np.where(better, Decision.DIVERGED_ACCEPT_FUSED.value, Decision.DIVERGED_KEEP_LOCAL.value),
    )
    accept = objects[~comb.converged & better]
    mean[accept], var[accept] = comb.mean[~comb.converged & better], comb.var[~comb.converged & better]
    fused_mean, fused_var, score = base.fused_mean.copy(), base.fused_var.copy(), base.score.copy()
    fused_mean[objects], fused_var[objects], score[objects] = comb.mean, comb.var, comb.score
    return Decisions(code, mean, var, fused_mean, fused_var, score)
