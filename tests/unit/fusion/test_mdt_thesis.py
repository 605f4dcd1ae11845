"""The thesis's Maximum Deviation Test (§3.2.4): percentile values compared within 5 % of the fused one.

Hand-worked cases, the literal definition, and seeded Monte-Carlo checks at the ranges and sigmas that
desim's case-c tests see in real runs (measured; see CASE_C_SEEN).
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.stats import norm

from desim.fusion import max_deviation_test
from desim.fusion.mdt import MDT_PERCENTILES


def _by_definition(m_local, s_local, m_fused, s_fused, tolerance=0.05):
    """Thesis §3.2.4 steps 2-6, one percentile at a time."""
    score = 0
    for p in MDT_PERCENTILES:
        q_local, q_fused = norm.ppf(p, m_local, s_local), norm.ppf(p, m_fused, s_fused)
        score += abs(q_local - q_fused) <= tolerance * abs(q_fused)
    return score


def test_identical_readings_score_100():
    assert max_deviation_test(20.0, 1.0, 20.0, 1.0) == (100, True)
    score, converged = max_deviation_test([5.0, 40.0, 110.0], [0.1, 2.0, 3.0], [5.0, 40.0, 110.0], 1e-3 + 0.0)
    assert converged.tolist() == [True, False, False]  # a spread 2 m wider at 40 m misses the tails


def test_hand_worked_shifts():
    # Equal sigmas: every percentile value is 2 m apart; the allowance 5 % of 22 + z is 1.1 + 0.05 z < 2
    # for every z < 18: nothing agrees.
    assert max_deviation_test(20.0, 1.0, 22.0, 1.0) == (0, False)
    # 1 m apart: agree where 1 <= 0.05 (21 + z), z >= -1, p >= Phi(-1) = 0.1587: k = 16..99, 84 points.
    assert max_deviation_test(20.0, 1.0, 21.0, 1.0) == (84, False)
    # Same mean, sigma 2 vs 1 at 50 m: error |z|, allowance 2.5 + 0.05 z (fused sigma 1): agree for
    # z in [-2.381, 2.632], p in [0.0086, 0.9958]: all but p = 0.005, 99 points.
    assert max_deviation_test(50.0, 2.0, 50.0, 1.0) == (99, True)
    # The other way (fused sigma 2): allowance 2.5 + 0.1 z, agree for z >= -2.27 (p >= 0.0116): 99 again.
    assert max_deviation_test(50.0, 1.0, 50.0, 2.0) == (99, True)


def test_fig11_shifted_local_reading_scores_far_below_threshold():
    # Thesis Fig. 11: the local (blue) CDF lies visibly right of the fused one, score 25 < 95. A local
    # reading 1.2 m (1.2 fused sigmas, beyond the 1 m tolerance at 20 m) further and 1.5x as spread:
    score, converged = max_deviation_test(21.2, 1.5, 20.0, 1.0)
    assert score == 33 and not converged


def test_matches_the_definition_and_the_fused_value_is_the_reference():
    rng = np.random.default_rng(3)
    r = rng.uniform(5.0, 120.0, 40)
    cases = np.column_stack(
        (r + rng.normal(0, 1.0, 40), rng.uniform(0.05, 2, 40), r, rng.uniform(0.05, 2, 40))
    )
    score, _ = max_deviation_test(*cases.T)
    assert score.tolist() == [_by_definition(*c) for c in cases]
    assert max_deviation_test(20.0, 1.0, 21.0, 1.0, tolerance=0.1)[0] == _by_definition(20, 1, 21, 1, 0.1)
    # relative to the fused value: 1 m is within 5 % of 21 m at more percentiles than of 20 m
    assert max_deviation_test(21.0, 1.0, 20.0, 1.0)[0] < max_deviation_test(20.0, 1.0, 21.0, 1.0)[0]


def test_errors_name_what_is_allowed():
    with pytest.raises(ValueError, match="sigmas"):
        max_deviation_test(20.0, 0.0, 20.0, 1.0)
    with pytest.raises(ValueError, match="relative deviation, 0..1"):
        max_deviation_test(20.0, 1.0, 20.0, 1.0, tolerance=5)


CASE_C_SEEN = Path(__file__).parent / "data" / "case_c_seen.csv"
"""Fused range and both sigmas of every case-c test of two setting-1 runs (its header says which): range
q10/q50/q90 10.5 / 42.5 / 107 m, sigma local 0.30 / 0.62 / 1.31 m, fused 0.43 / 0.70 / 1.18 m (tracks
estimate the vehicle centre; the sigma is mostly where the centre lies behind the visible face,
desim.perception.centre)."""


def _seen_pairs(n: int, seed: int):
    """n unbiased (local, fused) readings of objects drawn from CASE_C_SEEN: means truth + sigma N(0, 1)."""
    r, s_local, s_fused = np.loadtxt(CASE_C_SEEN, delimiter=",", comments="#", skiprows=3).T
    rng = np.random.default_rng(seed)
    k = rng.integers(0, len(r), n)
    r, s_local, s_fused = r[k], s_local[k], s_fused[k]
    m_local = r + s_local * rng.standard_normal(n)
    m_fused = r + s_fused * rng.standard_normal(n)
    return rng, m_local, s_local, m_fused, s_fused


def test_unbiased_readings_converge_where_the_tolerance_exceeds_their_spread():
    # 4,000 unbiased pairs at the ranges and sigmas real case-c tests see. Where 5 % of the range is at
    # least 2 combined sigmas (55 % of them) >= 90 % converge (measured 97.2 %). At shorter ranges 5 % of
    # the distance is below the readings' own spread and the thesis's test cannot tell them apart
    # (31 %): overall 67 % (README, "The Maximum Deviation Test").
    _, m_l, s_l, m_f, s_f = _seen_pairs(4000, seed=1)
    converged = max_deviation_test(m_l, s_l, m_f, s_f)[1]
    wide = 0.05 * m_f >= 2 * np.hypot(s_l, s_f)
    assert wide.sum() >= 2000
    assert converged[wide].mean() >= 0.90
    assert converged[~wide].mean() < converged[wide].mean()


def test_readings_further_apart_than_both_3_sigmas_and_the_tolerance_diverge():
    # 4,000 pairs whose means differ by 1-2x the larger of 3 combined sigmas and 5 % of the fused range.
    rng, m_l, s_l, m_f, s_f = _seen_pairs(4000, seed=2)
    gap = np.maximum(3 * np.hypot(s_l, s_f), 0.05 * m_f) * rng.uniform(1.0, 2.0, len(m_f))
    m_l = m_f + rng.choice([-1.0, 1.0], len(m_f)) * gap
    score, converged = max_deviation_test(m_l, s_l, m_f, s_f)
    assert 1 - converged.mean() >= 0.95
    assert np.all(score <= 50)  # the median and at least half the percentiles fail


def test_the_sigma_floor_variant_lets_honest_readings_converge_and_still_splits_distant_ones():
    # fusion.tolerance_sigmas (not the thesis's test): the allowance is at least 2.5 combined sigmas. The
    # same 4,000 unbiased pairs as above converge in >= 90 % (measured 95.9 %; the thesis's test 67 %), the
    # same far pairs still diverge (measured 100 %), and 0 is the thesis's test exactly.
    _, m_l, s_l, m_f, s_f = _seen_pairs(4000, seed=1)
    assert max_deviation_test(m_l, s_l, m_f, s_f, tolerance_sigmas=2.5)[1].mean() >= 0.90
    np.testing.assert_array_equal(
        max_deviation_test(m_l, s_l, m_f, s_f, tolerance_sigmas=0.0)[0],
        max_deviation_test(m_l, s_l, m_f, s_f)[0],
    )
    rng, m_l, s_l, m_f, s_f = _seen_pairs(4000, seed=2)
    gap = np.maximum(3 * np.hypot(s_l, s_f), 0.05 * m_f) * rng.uniform(1.0, 2.0, len(m_f))
    m_l = m_f + rng.choice([-1.0, 1.0], len(m_f)) * gap
    assert 1 - max_deviation_test(m_l, s_l, m_f, s_f, tolerance_sigmas=2.5)[1].mean() >= 0.95
    # the trade-off: a shift of 0.7 combined sigmas (desim's reading of Fig. 11) is consistent, so it
    # converges under the floor while the thesis's test flags it
    assert max_deviation_test(21.2, 1.5, 20.0, 1.0, tolerance_sigmas=2.5) == (100, True)
    with pytest.raises(ValueError, match="tolerance_sigmas"):
        max_deviation_test(20.0, 1.0, 20.0, 1.0, tolerance_sigmas=-1.0)
