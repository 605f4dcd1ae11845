"""Data association of received points with local ones by nearest neighbours (thesis §3.2.3, Algorithm 2),
by Euclidean distance or by bearing from the local sensor (thesis §5 uses angles), and the region
both agents can see (thesis §4.1 "region of overlap").

Every local point is its own class, so the k-NN vote of Algorithm 2 reduces to: each received point
joins its nearest local point within the gate. With the "angle" metric the nearest candidates in
bearing (a periodic 1-D cKDTree, so +-pi wrap around) must also pass a range gate; the first of the
`k` nearest that does wins. With "mahalanobis" the distance is d^2 = e^T (P_a + P_b)^-1 e of the two
estimates' difference e under both covariances, gated at the chi-square 2-dof 99 % quantile: the gate
then follows how well each object is known (tracks estimate a vehicle's centre with a sigma up to ~1.3 m
along the line of sight, beyond a fixed 2.5 m gate for two honest estimates of one car). Received points
no local point claims are grouped among themselves (connected components of the same gates): each group
is one object only the fused map holds.
"""

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from desim.fusion import association_core

DISTANCE_GATE_M = 2.5  # project default (config): under a 3.2-3.5 m lane width, lane neighbours apart
ANGLE_GATE_RAD = np.radians(2.0)  # project default (config): four 0.5 deg LIDAR beams (thesis §4.1)
RANGE_GATE_M = 2.5  # project default (config): the distance gate, along the line of sight
CANDIDATES = 4  # project default: nearest local points in bearing tried against the range gate
MAHALANOBIS_GATE = 9.21  # chi-square 2 dof, 99 % quantile (as the tracker's gate, desim.perception.tracking)
_TWO_PI = 2.0 * np.pi
METRICS = ("distance", "angle", "mahalanobis")


@dataclass(frozen=True)
class Association:
    """Received points grouped into objects: groups 0..n_local-1 are the local points, the rest fused-only."""

    n_local: int
    group_of_other: np.ndarray  # (m,) object of each received point; < n_local: that local point
    n_groups: int

    @property
    def unmatched_local(self) -> np.ndarray:
        """Local points no received point joined (thesis §3.2 case b)."""
        return np.setdiff1d(np.arange(self.n_local), self.group_of_other)

    @property
    def unmatched_other(self) -> np.ndarray:
        """Received points no local point claimed (thesis §3.2 case a)."""
        return np.flatnonzero(self.group_of_other >= self.n_local)

    def pairs(self) -> list[tuple[int, np.ndarray]]:
        """(local index, indices of the received points it was associated with), by local index."""
        matched = np.flatnonzero(self.group_of_other < self.n_local)
        others = matched[np.argsort(self.group_of_other[matched], kind="stable")]
        local, starts = np.unique(self.group_of_other[others], return_index=True)
        return list(zip(local.tolist(), np.split(others, starts)[1:], strict=True))


def _polar(xy: np.ndarray, sensor_xy) -> tuple[np.ndarray, np.ndarray]:
    """Bearing in [0, 2 pi) as (n, 1) tree data and range (n,) from the sensor."""
    d = xy - np.asarray(sensor_xy, dtype=float)
    bearing_rad = np.mod(np.arctan2(d[:, 1], d[:, 0]), _TWO_PI)
    bearing_rad[bearing_rad >= _TWO_PI] = 0.0  # mod of a tiny negative rounds up to 2 pi
    return bearing_rad[:, None], np.hypot(d[:, 0], d[:, 1])


def _within_gates(metric, range_a, range_b, range_gate_m) -> np.ndarray:
    """Secondary gate: the range gate for "angle", none for "distance"."""
    return (
        np.abs(range_a - range_b) <= range_gate_m if metric == "angle" else np.ones(np.shape(range_a), bool)
    )


def _cluster(features, ranges, boxsize, gate, metric, range_gate_m) -> tuple[np.ndarray, int]:
    """Component labels of points linked when within the gates of each other."""
    n = len(features)
    if n < 2:  # nothing to link (most evaluations): skip building a tree and a graph
        return np.arange(n), n
    links = cKDTree(features, boxsize=boxsize).query_pairs(gate, output_type="ndarray").reshape(-1, 2)
    links = links[_within_gates(metric, ranges[links[:, 0]], ranges[links[:, 1]], range_gate_m)]
    graph = coo_matrix((np.ones(len(links)), (links[:, 0], links[:, 1])), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    return labels, count


def _associate_mahalanobis(local, local_cov, other, other_cov) -> Association:
    """Each received point to its nearest local point in Mahalanobis distance within MAHALANOBIS_GATE; the
    rest grouped by the same gate (compiled: desim.fusion.association_core)."""
    group, n_groups = association_core.groups(local, local_cov, other, other_cov, MAHALANOBIS_GATE)
    return Association(n_local=len(local), group_of_other=group, n_groups=n_groups)


def associate(
    local_xy,
    other_xy,
    *,
    local_cov=None,
    other_cov=None,
    metric: str = "distance",
    gate_m: float = DISTANCE_GATE_M,
    gate_rad: float = ANGLE_GATE_RAD,
    range_gate_m: float = RANGE_GATE_M,
    sensor_xy=(0.0, 0.0),
    k: int = CANDIDATES,
) -> Association:
    """Associate received points (m, 2) with local points (n, 2), both in the local frame (§3.2.3, §5).

    "distance": nearest local point within `gate_m`. "angle": among the `k` nearest local points in
    bearing from `sensor_xy` within `gate_rad`, the nearest whose range differs by <= `range_gate_m`.
    "mahalanobis": nearest under both covariances (`local_cov` (n, 2, 2), `other_cov` (m, 2, 2)).
    """
    if metric not in METRICS:
        raise ValueError(f"unknown association metric {metric!r}; allowed: {', '.join(METRICS)}")
    local = np.asarray(local_xy, dtype=float).reshape(-1, 2)
    other = np.asarray(other_xy, dtype=float).reshape(-1, 2)
    if metric == "mahalanobis":
        if local_cov is None or other_cov is None:
            raise ValueError("the mahalanobis metric needs local_cov and other_cov")
        covs = (np.asarray(c, dtype=float).reshape(-1, 2, 2) for c in (local_cov, other_cov))
        return _associate_mahalanobis(local, next(covs), other, next(covs))
    if metric == "angle":
        (f_local, r_local), (f_other, r_other) = _polar(local, sensor_xy), _polar(other, sensor_xy)
        boxsize, gate = _TWO_PI, gate_rad
    else:
        f_local, r_local, f_other, r_other = local, np.zeros(len(local)), other, np.zeros(len(other))
        boxsize, gate = None, gate_m
    group = np.full(len(other), -1, dtype=np.intp)
    if len(local) and len(other):
        _, idx = cKDTree(f_local, boxsize=boxsize).query(
            f_other, k=range(1, k + 1), distance_upper_bound=gate
        )
        found = idx < len(local)
        ok = found & _within_gates(metric, r_local[np.where(found, idx, 0)], r_other[:, None], range_gate_m)
        first = np.argmax(ok, axis=1)
        group = np.where(ok.any(axis=1), idx[np.arange(len(other)), first], -1)
    left = np.flatnonzero(group < 0)
    labels, count = _cluster(f_other[left], r_other[left], boxsize, gate, metric, range_gate_m)
    group[left] = len(local) + labels
    return Association(n_local=len(local), group_of_other=group, n_groups=len(local) + count)


def common_region(points_xy, own_sensor_xy, other_sensors_xy, *, range_m: float) -> np.ndarray:
    """Mask (n,) of points within `range_m` of their own sensor and of at least one other (thesis §4.1).

    The region of overlap: for local points own = the local sensor, others = the senders; for points
    received from one sender own = that sender (or (n, 2), one per point), others = [the local sensor].
    """
    xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    own_m = np.linalg.norm(xy - np.asarray(own_sensor_xy, dtype=float), axis=-1)
    others = np.asarray(other_sensors_xy, dtype=float).reshape(-1, 2)
    other_m = np.linalg.norm(xy[:, None, :] - others[None, :, :], axis=-1)
    return (own_m <= range_m) & (other_m <= range_m).any(axis=1)
