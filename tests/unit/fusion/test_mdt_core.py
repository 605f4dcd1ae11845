"""The compiled MDT scores are the array form's (n, 100) agreement counts, pair for pair."""

import numpy as np
import pytest

from desim.fusion import mdt


def _array_scores(m1, s1, m2, s2, tolerance, tolerance_sigmas):
    z = mdt._Z_PERCENTILES
    error = np.abs((m1 - m2)[:, None] + z * (s1 - s2)[:, None])
    allowed = tolerance * np.abs(m2[:, None] + z * s2[:, None])
    if tolerance_sigmas:
        allowed = np.maximum(allowed, tolerance_sigmas * np.hypot(s1, s2)[:, None])
    return np.count_nonzero(error <= allowed, axis=1)


@pytest.mark.parametrize("tolerance_sigmas", [0.0, 2.5])
def test_scores_equal_the_array_form_on_random_readings(tolerance_sigmas):
    rng = np.random.default_rng(int(tolerance_sigmas * 10))
    n = 4000
    m2 = rng.uniform(2.0, 120.0, n)  # ranges to obstacles, m
    s1, s2 = rng.uniform(0.05, 3.0, n), rng.uniform(0.05, 3.0, n)
    m1 = m2 + rng.normal(0.0, 1.0, n) * np.hypot(s1, s2) * rng.choice([0.3, 1.0, 3.0], n)
    got, _ = mdt.max_deviation_test(m1, s1, m2, s2, tolerance_sigmas=tolerance_sigmas)
    want = _array_scores(m1, s1, m2, s2, mdt.MDT_TOLERANCE, tolerance_sigmas)
    assert 0 < (want == 100).sum() < n and (want == 0).sum() > 0  # the cases span the whole score range
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize(
    "args",
    [
        (20.0, 0.0, 20.0, 1.0),  # a zero sigma, scalars (broadcast)
        (np.array([20.0, np.nan]), np.ones(2), np.full(2, 20.0), np.ones(2)),  # a NaN mean, pairs as given
        (np.full(2, 20.0), np.array([1.0, np.inf]), np.full(2, 20.0), np.ones(2)),  # an infinite sigma
    ],
)
def test_bad_readings_are_refused_on_either_path(args):
    with pytest.raises(ValueError, match="means must be finite and sigmas finite and > 0"):
        mdt.max_deviation_test(*args)


def test_scores_keep_the_readings_shape():
    score, converged = mdt.max_deviation_test(np.full((2, 3), 20.0), 1.0, np.full((2, 3), 20.0), 1.0)
    assert score.shape == converged.shape == (2, 3) and (score == 100).all()
