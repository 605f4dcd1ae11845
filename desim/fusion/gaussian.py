"""Precision-weighted fusion of Gaussians, many groups at once (thesis §3.2.3 "weighted normal addition").

The thesis prints the fused mean as (s1^2 m1 + s2^2 m2) / (s1^2 + s2^2); that weights the NOISIER
reading more and is a typo (REFERENCE.md). This module implements the correct form, the product of
the Gaussians: 1/s^2 = sum_i w_i / s_i^2, m = s^2 sum_i w_i m_i / s_i^2, for two readings
m = (s2^2 m1 + s1^2 m2) / (s1^2 + s2^2). The optional health weights w_i >= 0 (thesis §7: each agent
shares an accuracy weight with its map) scale each contributor's precision; w = 1 is plain fusion,
w = 0 leaves the contributor out.

Contributors are grouped by `group` (n,) labels 0..n_groups-1 and summed per group
(desim.fusion.gaussian_core); with
`group=None` all contributors form one group and the result is unbatched. A group without any
precision (no member, or all weights 0) comes out with infinite variance and a nan mean.
"""

import numpy as np

from desim.fusion import gaussian_core


def _labels(n: int, group, n_groups: int | None) -> tuple[np.ndarray, int]:
    """Group labels (n,) and group count; one group when `group` is None."""
    if group is None:
        return np.zeros(n, dtype=np.intp), 1
    labels = np.asarray(group, dtype=np.intp).reshape(-1)
    if labels.shape != (n,):
        raise ValueError(f"group must be {n} labels")
    count = int(n_groups if n_groups is not None else (labels.max() + 1 if n else 0))
    if n and (labels.min() < 0 or labels.max() >= count):
        raise ValueError(f"group labels must be in 0..{count - 1} (n_groups {count})")
    return labels, count


def _weights(n: int, weight) -> np.ndarray:
    """Health weights (n,), 1 when not given (thesis §7)."""
    w = np.ones(n) if weight is None else np.broadcast_to(np.asarray(weight, dtype=float), (n,))
    if not (np.isfinite(w) & (w >= 0)).all():
        raise ValueError("health weights must be finite and >= 0")
    return w


def fuse_1d(mean, var, group=None, n_groups: int | None = None, weight=None):
    """Fused (mean, var) of 1-D Gaussians per group: 1/s^2 = sum w_i/s_i^2, m = s^2 sum w_i m_i/s_i^2.

    Precision-weighted (product of Gaussians; the thesis §3.2.3 mean formula is a typo, REFERENCE.md).
    `var` > 0; an infinite variance is a contributor without information (thesis §4.1.1).
    """
    m = np.asarray(mean, dtype=float).reshape(-1)
    v = np.asarray(var, dtype=float).reshape(-1)
    if m.shape != v.shape or not (v > 0).all():
        raise ValueError("mean and var must have the same length and var must be > 0")
    labels, count = _labels(len(m), group, n_groups)
    mean_fused, var_fused = gaussian_core.fuse_1d(m, v, labels, count, _weights(len(m), weight))
    return (mean_fused[0], var_fused[0]) if group is None else (mean_fused, var_fused)


def fuse_2d(mean_xy, cov, group=None, n_groups: int | None = None, weight=None):
    """Fused (mean (.., 2), cov (.., 2, 2)) per group in information form: Y = sum w_i P_i^-1, m = Y^-1 y.

    y = sum w_i P_i^-1 m_i (information filter form of the product of Gaussians; thesis §3.2.3 in 2-D).
    Covariances must be positive definite.
    """
    m = np.asarray(mean_xy, dtype=float).reshape(-1, 2)
    p = np.asarray(cov, dtype=float).reshape(-1, 2, 2)
    det = p[:, 0, 0] * p[:, 1, 1] - p[:, 0, 1] * p[:, 1, 0]
    if len(p) != len(m) or not ((p[:, 0, 0] > 0) & (det > 0)).all():
        raise ValueError("mean_xy (n, 2) and cov (n, 2, 2) must match and cov be positive definite")
    labels, count = _labels(len(m), group, n_groups)
    mean_fused, cov_fused = gaussian_core.fuse_2d(m, p, labels, count, _weights(len(m), weight))
    return (mean_fused[0], cov_fused[0]) if group is None else (mean_fused, cov_fused)
