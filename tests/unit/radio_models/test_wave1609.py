import numpy as np
import pytest

from radio_models import wave1609

MS = 1e-3


def test_channel_frequencies_and_rsu_eirp():
    assert wave1609.channel_frequency_hz(172) == pytest.approx(5.860e9)
    assert wave1609.channel_frequency_hz(wave1609.CCH) == pytest.approx(5.890e9)
    assert wave1609.channel_frequency_hz(184) == pytest.approx(5.920e9)
    assert wave1609.channel_frequency_hz(180) == pytest.approx(5.900e9)  # 10 MHz spacing between 172 and 184
    assert wave1609.RSU_EIRP_LIMIT_DBM[178] == 33 and wave1609.RSU_EIRP_LIMIT_DBM[182] == 23
    with pytest.raises(ValueError, match="172, 174"):
        wave1609.channel_frequency_hz(175)


@pytest.mark.parametrize(
    ("t_s", "kind", "guard"),
    [
        (0.0, "cch", True),
        (0.0039, "cch", True),
        (0.004, "cch", False),  # CCH guard is [0, 4) ms
        (0.049, "cch", False),
        (0.050, "sch", True),  # SCH interval [50, 100) ms, guard [50, 54)
        (0.0539, "sch", True),
        (0.054, "sch", False),
        (0.0999, "sch", False),
        (0.104, "cch", False),  # 0.104 % 0.1 is 0.00399999... in floating point
        (12.3535, "sch", True),
    ],
)
def test_interval_of(t_s, kind, guard):
    assert wave1609.interval_of(t_s) == (kind, guard)


def test_interval_of_is_vectorised():
    kinds, guards = wave1609.interval_of(np.array([0.01, 0.06, 0.151]))
    assert kinds.tolist() == ["cch", "sch", "sch"] and guards.tolist() == [False, False, True]


@pytest.mark.parametrize(
    ("t_s", "channel", "expected_s"),
    [
        (0.049, "cch", 0.104),  # 49 + 1 = 50 ms is not before the interval end -> next CCH after its guard
        (0.0485, "cch", 0.0485),  # ends at 49.5 ms < 50 ms
        (0.001, "cch", 0.004),  # in the CCH guard -> at its end
        (0.010, "cch", 0.010),
        (0.070, "cch", 0.104),  # during the SCH interval -> next CCH interval
        (0.020, "sch", 0.054),  # during CCH -> SCH interval 54..100 ms
        (0.052, "sch", 0.054),  # SCH guard
        (0.060, "sch", 0.060),
        (0.0985, "sch", 0.0985),  # ends at 99.5 ms
        (0.0995, "sch", 0.154),  # would end at 100.5 ms -> next SCH interval
        (0.104, "cch", 0.104),  # exactly at the end of the guard
    ],
)
def test_next_start_of_a_1_ms_frame_in_alternating_mode(t_s, channel, expected_s):
    assert wave1609.next_start_s(t_s, 1 * MS, channel, "alternating") == pytest.approx(expected_s, abs=1e-12)


def test_next_start_in_continuous_mode_is_immediate_and_vectorised():
    t = np.array([0.001, 0.049, 0.0995])
    np.testing.assert_array_equal(wave1609.next_start_s(t, 1 * MS, "cch", "continuous"), t)
    np.testing.assert_allclose(wave1609.next_start_s(t, 1 * MS, "cch", "alternating"), [0.004, 0.104, 0.104])
    np.testing.assert_allclose(
        wave1609.next_start_s(0.040, np.array([1, 9.9, 10, 45]) * MS, "cch", "alternating"),
        [0.040, 0.040, 0.104, 0.104],  # 40 + 10 = 50 ms is not before the end
    )


def test_bad_arguments_name_what_is_allowed():
    with pytest.raises(ValueError, match="cch, sch"):
        wave1609.next_start_s(0.0, MS, "ach", "alternating")
    with pytest.raises(ValueError, match="continuous, alternating"):
        wave1609.next_start_s(0.0, MS, "cch", "extended")
    with pytest.raises(ValueError, match="46 ms"):
        wave1609.next_start_s(0.0, 0.046, "cch", "alternating")


def test_listening_for_the_whole_frame():
    start = np.array([0.010, 0.002, 0.0495, 0.054, 0.060, 0.104])
    end = start + 0.5 * MS
    # CCH (after guard 4..50 ms): in, in guard, in (ends at 50.0), SCH time, SCH time, in
    np.testing.assert_array_equal(
        wave1609.listening(start, end, "cch", "alternating"), [True, False, True, False, False, True]
    )
    np.testing.assert_array_equal(
        wave1609.listening(start, end, "sch", "alternating"), [False, False, False, True, True, False]
    )
    assert wave1609.listening(0.049, 0.051, "cch", "alternating") == np.False_  # spans the switch
    np.testing.assert_array_equal(wave1609.listening(start, end, "sch", "continuous"), np.ones(6, bool))


@pytest.mark.parametrize(
    ("t_s", "kind", "end_s"),
    [(0.0, "cch", 0.05), (0.049, "cch", 0.05), (0.07, "cch", 0.05), (0.104, "cch", 0.15), (0.07, "sch", 0.1)],
)
def test_interval_end_is_that_of_the_latest_interval_of_the_channel(t_s, kind, end_s):
    assert wave1609.interval_end_s(t_s, kind) == pytest.approx(end_s)
