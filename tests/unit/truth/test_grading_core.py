"""The grading's compiled steps (desim.truth.grading_core) against the numpy array code they replace, bit
for bit, on random inputs with the edge cases (NaN, empty maps, ties at the gate)."""

import numpy as np
import pytest

from desim.geometry import largest_sigma_m
from desim.truth import grading_core
from desim.truth.grading import TOLERANCE_M, assign


def test_pairwise_sum_is_numpys_sum():
    rng = np.random.default_rng(3)
    for n in [*range(0, 300), *rng.integers(300, 5000, 60).tolist()]:
        values = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, n)
        assert grading_core.pairwise_sum(values) == np.sum(values), n


def _numpy_neighbours(x, y, length, width, row, own, points, range_m):
    """grading.Neighbours.of as array code."""
    half_diagonal_m = float(np.hypot(length, width).max(initial=0.0)) / 2
    farthest_m = float(np.hypot(*(points - own).T).max(initial=0.0))
    reach_m = farthest_m + TOLERANCE_M + 1.0 + half_diagonal_m
    if not np.isfinite(reach_m):
        return np.flatnonzero(np.arange(len(x)) != row), np.inf
    reach_m = max(range_m, reach_m)
    inside = np.hypot(x - own[0], y - own[1]) <= reach_m
    inside[row] = False
    return np.flatnonzero(inside), reach_m - farthest_m - half_diagonal_m


@pytest.mark.parametrize("seed", range(40))
def test_neighbour_rows_are_the_array_codes(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 80))
    x, y = rng.uniform(0, 600, n), rng.uniform(-10, 10, n)
    length, width = rng.uniform(4, 12, n), rng.uniform(1.6, 2.6, n)
    row = int(rng.integers(n))
    own = np.array([x[row], y[row]])
    points = own + rng.normal(0, 60, (int(rng.integers(0, 30)), 2))
    if seed % 7 == 3 and len(points):
        points[0, 1] = np.nan
    if seed % 11 == 5:
        length[0] = np.nan
    range_m = float(rng.choice([0.0, 50.0, 100.0, 500.0]))
    want = _numpy_neighbours(x, y, length, width, row, own, points, range_m)
    got = grading_core.neighbour_rows(x, y, length, width, row, *own, points, range_m, TOLERANCE_M)
    assert got[0].tolist() == want[0].tolist() and got[1] == want[1]


def _numpy_assign(distance_m, sigma_m, gate_m=TOLERANCE_M):
    """grading.assign as array code."""
    from scipy.optimize import linear_sum_assignment

    p, b = distance_m.shape
    estimate, assigned = np.full(b, -1), np.zeros(p, bool)
    allowed = distance_m <= gate_m
    rows, cols = np.flatnonzero(allowed.any(axis=1)), np.flatnonzero(allowed.any(axis=0))
    if len(rows):
        sub, ok = distance_m[np.ix_(rows, cols)], allowed[np.ix_(rows, cols)]
        r, c = linear_sum_assignment(np.where(ok, sub, sub[ok].sum() + 1.0))
        keep = ok[r, c]
        estimate[cols[c[keep]]] = rows[r[keep]]
        assigned[rows[r[keep]]] = True
    has = estimate >= 0
    distance, sigma = np.full(b, np.inf), np.full(b, np.nan)
    distance[has] = distance_m[estimate[has], np.flatnonzero(has)]
    sigma[has] = sigma_m[estimate[has]]
    return estimate, distance, sigma, assigned


def _numpy_reported(estimate, distance_m, sigma_m):
    """The estimate a detections row describes per vehicle, as array code."""
    p, b = distance_m.shape
    if p == 0:
        return np.full(b, -1), np.full(b, np.inf), np.full(b, np.nan)
    index = np.where(estimate >= 0, estimate, distance_m.argmin(axis=0))
    return index, distance_m[index, np.arange(b)], sigma_m[index]


@pytest.mark.parametrize("seed", range(60))
def test_assignment_and_reported_estimates_are_the_array_codes(seed):
    rng = np.random.default_rng(100 + seed)
    p, b = int(rng.integers(0, 25)), int(rng.integers(0, 30))
    distance = np.maximum(rng.normal(1.5, 1.5, (p, b)), 0.0)  # many zeros (inside a box) and near the gate
    distance[rng.random((p, b)) < 0.05] = TOLERANCE_M
    if seed % 9 == 4 and p and b:
        distance[0, 0] = np.nan
    sigma = rng.uniform(0.1, 3.0, p)
    got, want = assign(distance, sigma), _numpy_assign(distance, sigma)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)
        np.testing.assert_array_equal(np.signbit(g), np.signbit(w))
    columns = np.flatnonzero(rng.random(b) < 0.5)
    for g, w in zip(
        grading_core.reported_at(got.estimate, distance, sigma, columns),
        (a[columns] for a in _numpy_reported(got.estimate, distance, sigma)),
        strict=True,
    ):
        np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("seed", range(30))
def test_local_misses_are_the_array_codes(seed):
    rng = np.random.default_rng(200 + seed)
    n, b = 60, int(rng.integers(0, 40))
    x, y = rng.uniform(0, 300, n), rng.uniform(-10, 10, n)
    others = np.sort(rng.choice(n, b, replace=False))
    local = (rng.integers(-1, 5, b), np.where(rng.random(b) < 0.2, np.nan, rng.uniform(0, 4, b)))
    final = (rng.integers(-1, 5, b), rng.uniform(0, 4, b))
    own = (float(x[0]), float(y[0]))
    dist, columns, missed, passed = grading_core.local_misses(x, y, others, *own, 100.0, 2.0, local, final)
    want_dist = np.hypot(x[others] - own[0], y[others] - own[1])
    near = np.flatnonzero(want_dist <= 100.0)
    miss = local[0][near] < 0
    fn = np.flatnonzero(miss | (local[1][near] > 2.0))
    np.testing.assert_array_equal(dist, want_dist)
    np.testing.assert_array_equal(columns, near[fn])
    np.testing.assert_array_equal(missed, miss[fn])
    np.testing.assert_array_equal(passed, ((final[0][near] >= 0) & (final[1][near] <= 2.0))[fn])


def test_assign_refuses_a_sigma_count_other_than_the_estimates():
    with pytest.raises(ValueError, match="one sigma per estimate"):
        assign(np.zeros((3, 2)), np.ones(2))


def test_largest_sigma_is_the_array_codes():
    rng = np.random.default_rng(8)
    a = rng.normal(size=(500, 2, 2))
    cov = a @ a.transpose(0, 2, 1)
    cov[:50] = np.eye(2)  # equal axes: the inner root of 0
    cov[50, 0, 0] = np.nan
    cov[51] = [[1.0, 1.0], [1.0, 1.0]]  # h^2 - det exactly 0
    half_trace = (cov[:, 0, 0] + cov[:, 1, 1]) / 2
    det = cov[:, 0, 0] * cov[:, 1, 1] - cov[:, 0, 1] * cov[:, 1, 0]
    want = np.sqrt(half_trace + np.sqrt(np.maximum(half_trace**2 - det, 0.0)))
    got = largest_sigma_m(cov)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(np.signbit(got), np.signbit(want))
