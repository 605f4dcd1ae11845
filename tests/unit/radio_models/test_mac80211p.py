import numpy as np
import pytest

from radio_models import mac80211p


@pytest.mark.parametrize(
    ("ac", "aifs_us"),
    [("AC_VO", 32 + 2 * 13), ("AC_VI", 32 + 3 * 13), ("AC_BE", 32 + 6 * 13), ("AC_BK", 32 + 9 * 13)],
)
def test_aifs_is_sifs_plus_aifsn_slots(ac, aifs_us):
    assert mac80211p.aifs_s(ac) == pytest.approx(aifs_us * 1e-6)


def test_edca_table():
    assert mac80211p.EDCA["AC_VO"] == (2, 3, 7)
    assert mac80211p.EDCA["AC_VI"] == (3, 7, 15)
    assert mac80211p.EDCA["AC_BE"] == (6, 15, 1023)
    assert mac80211p.EDCA["AC_BK"] == (9, 15, 1023)
    with pytest.raises(ValueError, match="AC_VO, AC_VI, AC_BE, AC_BK"):
        mac80211p.aifs_s("AC_XX")


def test_backoff_is_uniform_on_zero_to_cw_min():
    slots = mac80211p.draw_backoff_slots("AC_VI", np.random.default_rng(0), 16_000)
    counts = np.bincount(slots)
    assert len(counts) == 8 and slots.min() == 0  # CWmin 7 -> values 0..7
    np.testing.assert_allclose(counts / len(slots), 1 / 8, atol=0.015)
    assert 0 <= int(mac80211p.draw_backoff_slots("AC_VO", np.random.default_rng(0))) <= 3


def test_bianchi_saturated_broadcast_success():
    # CWmin 15: W = 16, tau = 2/17, P = (15/17)^(10 - 1)
    assert mac80211p.saturated_broadcast_success(10, 15) == pytest.approx((15 / 17) ** 9)
    # CWmin 3: W = 4, tau = 0.4, P = 0.6^4 = 0.1296
    assert mac80211p.saturated_broadcast_success(5, 3) == pytest.approx(0.1296)
    np.testing.assert_allclose(mac80211p.saturated_broadcast_success(np.array([1, 2]), 15), [1.0, 15 / 17])
    with pytest.raises(ValueError, match="n_stations"):
        mac80211p.saturated_broadcast_success(0, 15)


def test_dcf_and_the_vulnerable_window():
    assert mac80211p.DCF == (2, 15, 1023)  # ns-3 OcbWifiMac without QoS: DIFS 58 us, CWmin 15
    assert 0 < mac80211p.VULNERABLE_US < mac80211p.SLOT_US  # a frame is sensed within the slot it starts
