"""Nearest-neighbour association on hand-built scenes (local frame, sensor at the origin)."""

import numpy as np
import pytest

from desim.fusion import associate, common_region

LOCAL = np.array(
    [
        [10.0, 0.0],  # 0: ahead
        [0.0, 20.0],  # 1: left
        [-30.0, 0.3],  # 2: behind, bearing pi - 0.01
        [0.0, -40.0],  # 3: right, no one else sees it
    ]
)
OTHER = np.array(
    [
        [10.4, 0.3],  # 0 -> local 0
        [0.5, 19.6],  # 1 -> local 1
        [-30.0, -0.3],  # 2 -> local 2; bearing -pi + 0.01, across the +-pi seam
        [60.0, 0.0],  # 3: bearing 0 like local 0 but 50 m further: a vehicle the local sensor missed
        [60.5, 0.2],  # 4: the same missed vehicle seen by another sender
        [10.2, -0.2],  # 5 -> local 0, a second contributor
    ]
)


def _check_scene(assoc):
    pairs = {local: others.tolist() for local, others in assoc.pairs()}
    assert pairs == {0: [0, 5], 1: [1], 2: [2]}
    assert assoc.unmatched_local.tolist() == [3]
    assert assoc.unmatched_other.tolist() == [3, 4]
    assert assoc.group_of_other[3] == assoc.group_of_other[4] == 4  # one fused-only object
    assert assoc.n_groups == 5


def test_distance_metric():
    _check_scene(associate(LOCAL, OTHER, metric="distance"))


def test_angle_metric_with_wrap_around_and_range_gate():
    _check_scene(associate(LOCAL, OTHER, metric="angle"))


def test_wrap_around_alone():
    # Bearings pi - 0.01 and -pi + 0.01 are 0.02 rad apart (within the 2 deg gate), not 2 pi - 0.02.
    assoc = associate([[-30.0, 0.3]], [[-30.0, -0.3]], metric="angle", gate_rad=0.025)
    assert assoc.group_of_other.tolist() == [0]
    assoc = associate([[-30.0, 0.3]], [[-30.0, -0.3]], metric="angle", gate_rad=0.015)
    assert assoc.group_of_other.tolist() == [1]


def test_angle_tolerates_lateral_spread_at_long_range():
    # 100 m out, 3 m lateral: 1.7 deg of bearing (within 2 deg) but 3.04 m apart (beyond 2.5 m).
    assert associate([[100.0, 0.0]], [[100.5, 3.0]], metric="angle").group_of_other.tolist() == [0]
    assert associate([[100.0, 0.0]], [[100.5, 3.0]], metric="distance").group_of_other.tolist() == [1]


def test_angle_tries_further_candidates_against_the_range_gate():
    # Nearest in bearing is local 0 (0.10 deg off) but 50 m short; local 1 (0.47 deg off) passes.
    assoc = associate([[10.0, 0.1], [60.0, 0.0]], [[60.4, 0.5]], metric="angle")
    assert assoc.group_of_other.tolist() == [1]
    assert associate(
        [[10.0, 0.1], [60.0, 0.0]], [[60.4, 0.5]], metric="angle", k=1
    ).group_of_other.tolist() == [2]


def test_empty_sides_and_bad_metric():
    assoc = associate(np.empty((0, 2)), OTHER[:2])
    assert assoc.unmatched_other.tolist() == [0, 1] and assoc.n_groups == 2 and assoc.pairs() == []
    assoc = associate(LOCAL, np.empty((0, 2)), metric="angle")
    assert assoc.unmatched_local.tolist() == [0, 1, 2, 3] and assoc.pairs() == []
    with pytest.raises(ValueError, match="allowed: distance, angle, mahalanobis"):
        associate(LOCAL, OTHER, metric="nearest")
    with pytest.raises(ValueError, match="needs local_cov and other_cov"):
        associate(LOCAL, OTHER, metric="mahalanobis")


def test_mahalanobis_gate_follows_the_covariances():
    # Two cars side by side on 3.2 m lanes, their centres known to 1.3 m along the road (x), 0.4 m across.
    local = [[20.0, 0.0], [20.0, 3.2]]
    cov = np.diag([1.3**2, 0.4**2])
    # A report of car 0 3 m behind (beyond the 2.5 m Euclidean gate, 1.6 combined sigmas) and one 1.2 m
    # across towards car 1 (nearer car 0 in sigmas: 2.1 vs 3.5); a third nowhere near either.
    other = [[17.0, 0.0], [20.0, 1.2], [20.0, 9.0]]
    covs = dict(local_cov=[cov, cov], other_cov=[cov, cov, cov])
    assoc = associate(local, other, metric="mahalanobis", **covs)
    # d^2 of the first: 3^2 / (2 * 1.69) = 2.66 <= 9.21; the third: (5.8)^2 / (2 * 0.16) = 105 to car 1
    assert assoc.group_of_other.tolist() == [0, 0, 2] and assoc.n_groups == 3
    assert associate(local, other, metric="distance").group_of_other.tolist() == [2, 0, 3]
    # Two received reports of one unseen car group together when consistent, apart when not.
    far = associate(local, [[60.0, 0.0], [61.5, 0.2], [60.0, 6.0]], metric="mahalanobis", **covs)
    assert far.group_of_other.tolist() == [2, 2, 3] and far.n_groups == 4


def test_common_region():
    # Local sensor at the origin, another at (150, 0), both 120 m range.
    points = [[100.0, 0.0], [10.0, 0.0], [140.0, 0.0]]
    assert common_region(points, (0.0, 0.0), [[150.0, 0.0]], range_m=120.0).tolist() == [True, False, False]
    # Points received from the other sender (own sensor per point), seen against the local sensor.
    assert common_region(points, [[150.0, 0.0]] * 3, [[0.0, 0.0]], range_m=120.0).tolist() == [
        True,
        False,
        False,
    ]
    # At least one of several senders is enough.
    assert common_region([[10.0, 0.0]], (0.0, 0.0), [[150.0, 0.0], [0.0, 50.0]], range_m=120.0).tolist() == [
        True
    ]


def _reference_mahalanobis(local, local_cov, other, other_cov, gate=9.21):
    """The association by whole arrays: pairwise d2, first argmin, scipy's connected components."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    def d2(a, ac, b, bc):
        e = b[None, :, :] - a[:, None, :]
        s = ac[:, None] + bc[None, :]
        det = s[..., 0, 0] * s[..., 1, 1] - s[..., 0, 1] * s[..., 1, 0]
        q = (
            e[..., 0] ** 2 * s[..., 1, 1]
            - 2 * e[..., 0] * e[..., 1] * s[..., 0, 1]
            + e[..., 1] ** 2 * s[..., 0, 0]
        )
        with np.errstate(invalid="ignore", divide="ignore"):  # NaN and singular cases
            return q / det

    group = np.full(len(other), -1, dtype=np.intp)
    if len(local) and len(other):
        m = d2(local, local_cov, other, other_cov)
        nearest = np.argmin(m, axis=0)
        group = np.where(m[nearest, np.arange(len(other))] <= gate, nearest, -1)
    left = np.flatnonzero(group < 0)
    labels, count = np.arange(len(left)), len(left)
    if len(left) > 1:
        m = d2(other[left], other_cov[left], other[left], other_cov[left])
        i, j = np.nonzero(np.triu(m <= gate, k=1))
        count, labels = connected_components(coo_matrix((np.ones(len(i)), (i, j)), shape=(len(left),) * 2))
    group[left] = len(local) + labels
    return group, len(local) + count


def _covariances(rng, n):
    a = rng.normal(0.0, 0.8, (n, 2, 2))
    return a @ a.transpose(0, 2, 1) + 0.05 * np.eye(2)


def test_mahalanobis_groups_are_those_of_pairwise_arrays_and_connected_components():
    """Random road scenes (clustered vehicles, honest and offset copies, NaN and singular estimates): the
    compiled association gives the groups of the array formulation."""
    rng = np.random.default_rng(5)
    for trial in range(400):
        n, m = int(rng.integers(0, 25)), int(rng.integers(0, 60))
        truth = rng.uniform(0.0, 120.0, (max(n, m, 1), 2)) * [1.0, 0.1]
        local = truth[rng.integers(0, len(truth), n)] + rng.normal(0.0, 0.7, (n, 2))
        other = truth[rng.integers(0, len(truth), m)] + rng.normal(0.0, 1.5, (m, 2))
        local_cov, other_cov = _covariances(rng, n), _covariances(rng, m)
        if trial % 7 == 3 and m:
            other[rng.integers(0, m)] = np.nan
        if trial % 11 == 5 and n:
            local_cov[rng.integers(0, n)] = 0.0  # singular with a singular received one: 0 / 0
            if m:
                other_cov[rng.integers(0, m)] = 0.0
        got = associate(local, other, local_cov=local_cov, other_cov=other_cov, metric="mahalanobis")
        group, n_groups = _reference_mahalanobis(local, local_cov, other, other_cov)
        assert got.group_of_other.tolist() == group.tolist(), trial
        assert got.n_groups == n_groups, trial
