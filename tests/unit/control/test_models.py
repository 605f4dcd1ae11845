"""IDM and MOBIL gap acceptance against hand calculations."""

import numpy as np
import pytest

from desim.control import IdmParams, gap_accepted, idm_accel

# a = 2 m/s^2, b = 4 m/s^2 (sqrt(ab) = 2.8284), T = 1 s, s0 = 2 m, v0 = 30 m/s, delta = 4
P = IdmParams(v0_mps=30.0, a_mps2=2.0, b_mps2=4.0, t_headway_s=1.0, s0_m=2.0)


def test_idm_matches_a_hand_calculation():
    # free term 1 - (20/30)^4 = 0.802469; s* = 2 + 20 + 20 * 5 / (2 * 2.828427) = 39.677670
    # a = 2 * (0.802469 - (39.677670 / 30)^2) = 2 * (0.802469 - 1.749242) = -1.893545
    assert idm_accel(20.0, 15.0, 30.0, P) == pytest.approx(-1.893545, abs=1e-5)


def test_idm_free_road_standstill_and_overlap():
    free = idm_accel(np.array([0.0, 20.0, 30.0]), 0.0, np.inf, P)
    assert free == pytest.approx([2.0, 2.0 * (1 - (20 / 30) ** 4), 0.0])  # a (1 - (v/v0)^4)
    assert idm_accel(0.0, 0.0, 2.0, P) == pytest.approx(2.0 * (1 - 0 - 1))  # at rest s0 behind: balance, 0
    assert idm_accel(10.0, 0.0, 0.0, P) < -1e9  # touching: no finite braking is enough
    # a faster leader shrinks s*: s* = max(s0, s0 + vT + v dv / 2 sqrt(ab)) >= s0
    assert idm_accel(20.0, 40.0, 30.0, P) == pytest.approx(2.0 * (1 - (20 / 30) ** 4 - (2.0 / 30) ** 2))


def test_idm_delta_is_a_parameter():
    assert idm_accel(15.0, 0.0, np.inf, P, delta=1.0) == pytest.approx(2.0 * 0.5)


def test_gap_acceptance_follows_the_mobil_safety_criterion():
    # new follower at 20 m/s behind the changer at 20 m/s: a_f = 2 (0.802469 - (22 / s)^2) >= -4
    # <=> (22 / s)^2 <= 2.802469 <=> s >= 22 / 1.674058 = 13.1418 m
    accept = gap_accepted(20.0, 0.0, np.inf, 20.0, np.array([13.0, 13.3]), P)
    assert accept.tolist() == [False, True]
    # the changer behind its new leader (both 20 m/s): the same threshold on the front gap
    accept = gap_accepted(20.0, 20.0, np.array([13.0, 13.3]), 0.0, np.inf, P)
    assert accept.tolist() == [False, True]
    # a fast follower closing in needs more: 25 m/s, s* = 2 + 25 + 25 * 5 / 5.656854 = 49.097 m;
    # 40 m behind: a_f = 2 (1 - (25/30)^4 - (49.097/40)^2) = 2 (0.517747 - 1.506565) = -1.98 -> accepted;
    # 30 m behind: 2 (0.517747 - 2.678396) = -4.32 -> refused
    assert gap_accepted(20.0, 0.0, np.inf, 25.0, np.array([40.0, 30.0]), P).tolist() == [True, False]
    # an empty lane is always safe; an object alongside (negative gap) never is
    assert gap_accepted(20.0, 0.0, np.inf, 0.0, np.inf, P)
    assert not gap_accepted(20.0, 20.0, -1.0, 0.0, np.inf, P)
    # a stricter b_safe refuses what the default accepts
    assert not gap_accepted(20.0, 0.0, np.inf, 25.0, 40.0, P, safe_decel_mps2=1.0)
