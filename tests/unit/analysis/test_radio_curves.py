"""Radio curves: closed forms and Monte Carlo against formulas derived here, airtimes, the report files."""

import csv
import math

import numpy as np
import pytest
from scipy.special import erf

from analysis.radio_curves import (
    airtimes,
    channel_curves,
    effective_threshold_dbm,
    first_below,
    stays_below,
    write_radio_report,
)
from desim.config import ChannelSection, ModelSpec, RadioSection

C_M_S = 299_792_458.0
N_DBPS = {3: 24, 4.5: 36, 6: 48, 9: 72, 12: 96, 18: 144, 24: 192, 27: 216}  # IEEE 802.11-2007 17, 10 MHz
SINR_THRESHOLD_DB = {3: 10, 4.5: 11, 6: 13, 9: 15, 12: 18, 18: 22, 24: 26, 27: 27}


def frequency_hz(number: int) -> float:
    return 5.0e9 + 5.0e6 * number


def fspl_db(d_m, f_hz) -> np.ndarray:
    return 20.0 * np.log10(4.0 * np.pi * np.maximum(d_m, 1.0) * f_hz / C_M_S)


def noise_dbm(noise_figure_db: float = 5.0) -> float:
    return -174.0 + 10.0 * math.log10(10e6) + noise_figure_db


def channel(
    number=178, shadowing=None, fading=None, reception=None, pathloss=None, **kwargs
) -> ChannelSection:
    return ChannelSection(
        number=number,
        pathloss=pathloss or ModelSpec(type="free_space"),
        shadowing=shadowing or ModelSpec(type="no_shadowing"),
        fading=fading or ModelSpec(type="no_fading"),
        reception=reception or ModelSpec(type="sensitivity", sensitivity_dbm=-92.0),
        **kwargs,
    )


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


@pytest.mark.parametrize("number", [178, 172])
def test_free_space_no_fading_steps_at_the_sensitivity_distance(number):
    # 20 dBm - 20 log10(4 pi d f / c) = -92 dBm  <=>  d = c / (4 pi f) 10^(112 / 20)
    d_star = C_M_S / (4.0 * np.pi * frequency_hz(number)) * 10.0 ** ((20.0 + 92.0) / 20.0)
    d = np.concatenate(
        (np.linspace(1.0, d_star * (1 - 1e-6), 50), np.linspace(d_star * (1 + 1e-6), 3000, 50))
    )
    c = channel(number)
    curves = channel_curves(c, d, rng())
    assert curves["method"] == "closed_form" and "monte_carlo_sigma" not in curves
    np.testing.assert_array_equal(curves["distance_m"], d)
    np.testing.assert_allclose(curves["mean_rx_dbm"], 20.0 - fspl_db(d, frequency_hz(number)), atol=1e-9)
    np.testing.assert_array_equal(curves["reception_probability"], (d < d_star).astype(float))


def test_user_given_frequency_overrides_the_channel_frequency():
    c = channel(178, pathloss=ModelSpec(type="free_space", frequency_hz=5.9e9))
    curves = channel_curves(c, np.array([10.0, 500.0]), rng())
    np.testing.assert_allclose(curves["mean_rx_dbm"], 20.0 - fspl_db(np.array([10.0, 500.0]), 5.9e9))


@pytest.mark.parametrize("rate", [6, 12])
def test_rayleigh_closed_form_is_exp_minus_x_over_w(rate):
    d = np.array([50.0, 200.0, 400.0, 600.0, 800.0, 1500.0, 3000.0])
    c = channel(fading=ModelSpec(type="rayleigh"), reception=ModelSpec(type="sinr"), rate_mbps=rate)
    x_dbm = max(-92.0, noise_dbm() + SINR_THRESHOLD_DB[rate])  # -86 dBm at 6 Mb/s, -81 dBm at 12 Mb/s
    assert effective_threshold_dbm(c) == pytest.approx(x_dbm)
    w_mw = 10.0 ** ((20.0 - fspl_db(d, frequency_hz(178))) / 10.0)
    x_mw = 10.0 ** (x_dbm / 10.0)
    # the medium loses a frame whose mean power already fails (below_sensitivity): 0 where W < x
    expected = np.where(w_mw >= x_mw, np.exp(-x_mw / w_mw), 0.0)
    assert (w_mw >= x_mw).sum() >= 3 and (w_mw < x_mw).sum() >= 1
    curves = channel_curves(c, d, rng())
    assert curves["method"] == "closed_form"
    np.testing.assert_allclose(curves["reception_probability"], expected, rtol=1e-10, atol=1e-15)


def test_nakagami_closed_form_agrees_with_forced_monte_carlo():
    d = np.linspace(20.0, 1400.0, 24)  # both sides of the m = 1.5 / 0.75 breakpoint at 80 m
    c = channel(fading=ModelSpec(type="nakagami"), reception=ModelSpec(type="sinr"))
    closed = channel_curves(c, d, rng())
    mc = channel_curves(c, d, rng(3), n_monte_carlo=4000, force_monte_carlo=True)
    assert closed["method"] == "closed_form" and mc["method"] == "monte_carlo"
    p = closed["reception_probability"]
    assert (p > 0.05).any() and (p < 0.95).any() and (p == 0).any()
    sigma = np.sqrt(p * (1 - p) / 4000)
    assert np.all(np.abs(mc["reception_probability"] - p) <= 4 * sigma + 1e-12)


@pytest.mark.parametrize(
    "reception",
    [ModelSpec(type="sensitivity", sensitivity_dbm=-90.0), ModelSpec(type="sinr", sensitivity_dbm=-92.0)],
)
def test_lognormal_shadowing_monte_carlo_matches_the_erf_formula(reception):
    sigma_db, n = 6.0, 3000
    d = np.linspace(100.0, 2500.0, 25)
    c = channel(shadowing=ModelSpec(type="lognormal", sigma_db=sigma_db), reception=reception)
    x_dbm = -90.0 if reception.type == "sensitivity" else noise_dbm() + 13.0
    margin = 20.0 - fspl_db(d, frequency_hz(178)) - x_dbm
    expected = 1.0 - 0.5 * (1.0 - erf(margin / (sigma_db * np.sqrt(2.0))))
    curves = channel_curves(c, d, rng(11), n_monte_carlo=n)
    assert curves["method"] == "monte_carlo"
    p = curves["reception_probability"]
    np.testing.assert_allclose(curves["monte_carlo_sigma"], np.sqrt(p * (1 - p) / n))
    standard_error = np.sqrt(expected * (1 - expected) / n)
    assert np.all(np.abs(p - expected) <= 4 * standard_error + 1e-12)
    assert ((expected > 0.1) & (expected < 0.9)).sum() >= 5


def test_correlated_shadowing_draws_independent_links():
    sigma_db, n = 6.0, 2000
    d = np.linspace(200.0, 2400.0, 12)
    c = channel(shadowing=ModelSpec(type="correlated_lognormal", sigma_db=sigma_db))
    margin = 20.0 - fspl_db(d, frequency_hz(178)) + 92.0
    expected = 0.5 * (1.0 + erf(margin / (sigma_db * np.sqrt(2.0))))
    p = channel_curves(c, d, rng(5), n_monte_carlo=n)["reception_probability"]
    # a sum of 256 sinusoids is Gaussian only approximately: 4 standard errors + 0.02
    assert np.all(np.abs(p - expected) <= 4 * np.sqrt(expected * (1 - expected) / n) + 0.02)


def test_vehicle_blockage_is_a_monte_carlo_nlosv_link():
    n = 3000
    d = np.linspace(100.0, 1200.0, 12)
    c = channel(vehicle_blockage=True)
    # 3GPP TR 37.885 NLOSv: loss N(9 + max(0, 15 log10 d - 41), 4.5) dB for a link behind one vehicle
    mu = 9.0 + np.maximum(0.0, 15.0 * np.log10(d) - 41.0)
    margin = 20.0 - fspl_db(d, frequency_hz(178)) + 92.0 - mu
    expected = 0.5 * (1.0 + erf(margin / (4.5 * np.sqrt(2.0))))
    curves = channel_curves(c, d, rng(9), n_monte_carlo=n)
    assert curves["method"] == "monte_carlo"
    np.testing.assert_allclose(curves["mean_rx_dbm"], 20.0 - fspl_db(d, frequency_hz(178)))  # no blockage
    assert np.all(
        np.abs(curves["reception_probability"] - expected)
        <= 4 * np.sqrt(expected * (1 - expected) / n) + 1e-12
    )


def test_default_channel_is_monte_carlo_over_two_ray():
    d = np.linspace(0.0, 3000.0, 61)  # Nakagami m = 0.75 lifts a few frames far beyond the mean-power range
    curves = channel_curves(RadioSection().cch, d, rng(), n_monte_carlo=500)
    assert curves["method"] == "monte_carlo"
    p = curves["reception_probability"]
    assert p[0] == 1.0 and p[-1] < 0.01 and np.all((p >= 0) & (p <= 1))
    assert curves["mean_rx_dbm"][0] > curves["mean_rx_dbm"][-1]


def test_unit_disk_is_cut_at_its_range():
    c = channel(pathloss=ModelSpec(type="unit_disk", range_m=300.0))
    curves = channel_curves(c, np.array([100.0, 299.0, 301.0, 1000.0]), rng())
    np.testing.assert_array_equal(curves["reception_probability"], [1.0, 1.0, 0.0, 0.0])
    assert np.isneginf(curves["mean_rx_dbm"][2:]).all()


def airtime_us(mpdu_bytes: int, rate) -> float:
    return 40.0 + 8.0 * math.ceil((16 + 8 * mpdu_bytes + 6) / N_DBPS[rate])


def mpdu(payload: int, security_bytes: int) -> int:
    wsmp = 2 + 1 + (1 if payload + security_bytes < 128 else 2)  # one-octet PSIDs
    return payload + security_bytes + wsmp + 2 + 26 + 4  # + EtherType LLC, QoS MAC header, FCS


@pytest.mark.parametrize(("security", "security_bytes"), [("none", 0), ("digest", 93), ("certificate", 200)])
def test_airtime_rows(security, security_bytes):
    radio = RadioSection(
        cch=ChannelSection(number=178, rate_mbps=12),
        sch=ChannelSection(number=172, rate_mbps=4.5),
        security=security,
        certificate_bytes=200,
    )
    rows = airtimes(radio)
    keys = {"cls", "objects", "payload_bytes", "mpdu_bytes", "rate_mbps", "airtime_us"}
    assert all(keys <= set(row) for row in rows)
    bsm, superframes = rows[0], rows[1:]
    assert bsm["cls"] == "bsm" and bsm["rate_mbps"] == 12
    assert 30 <= bsm["payload_bytes"] <= 50  # J2735 BSMcoreData in UPER: about 40 B
    assert bsm["mpdu_bytes"] == mpdu(bsm["payload_bytes"], security_bytes)
    assert bsm["airtime_us"] == pytest.approx(airtime_us(bsm["mpdu_bytes"], 12))
    assert [r["objects"] for r in superframes] == [0, 1, 5, 10, 20, 50]
    assert all(r["cls"] == "superframe" and r["rate_mbps"] == 4.5 for r in superframes)
    for r in superframes:
        assert r["mpdu_bytes"] == mpdu(r["payload_bytes"], security_bytes)
        assert r["airtime_us"] == pytest.approx(airtime_us(r["mpdu_bytes"], 4.5))
    for key in ("payload_bytes", "mpdu_bytes", "airtime_us"):
        values = [r[key] for r in superframes]
        assert all(b > a for a, b in zip(values, values[1:], strict=False)), key


def test_first_and_stays_below():
    d = np.arange(6.0) * 10
    p = np.array([1.0, 0.85, 0.95, 0.6, 0.4, 0.45])
    assert first_below(d, p, 0.9) == 10.0 and stays_below(d, p, 0.9) == 30.0
    assert first_below(d, p, 0.5) == 40.0 and stays_below(d, p, 0.5) == 40.0
    assert first_below(d, p, 0.3) is None and stays_below(d, p, 0.3) is None
    assert stays_below(d, p, 1.5) == 0.0


def test_write_radio_report(tmp_path):
    radio = RadioSection(cch=channel(178), sch=ChannelSection(number=172))
    summary = write_radio_report(radio, tmp_path / "out", max_distance_m=2000.0, n_points=41, seed=2)
    names = ("radio_cch.csv", "radio_sch.csv", "airtime.csv", "radio.png")
    assert set(summary["paths"]) == set(names)
    for name in names:
        assert summary["paths"][name] == tmp_path / "out" / name and (tmp_path / "out" / name).is_file()
    assert (tmp_path / "out" / "radio.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with (tmp_path / "out" / "radio_cch.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 41
    assert {"distance_m", "mean_rx_dbm", "reception_probability", "method"} <= set(rows[0])
    assert {r["method"] for r in rows} == {"closed_form"}
    # free space step at d*: the first grid distance (50 m apart) beyond it is where P < 0.9 and < 0.5
    d_star = C_M_S / (4.0 * np.pi * frequency_hz(178)) * 10.0 ** (112.0 / 20.0)
    first = 50.0 * math.ceil(d_star / 50.0)
    assert summary["cch"]["below_0.9_m"] == summary["cch"]["below_0.5_m"] == first
    assert summary["cch"]["stays_below_0.5_m"] == first and summary["cch"]["method"] == "closed_form"
    sch = summary["sch"]
    assert sch["method"] == "monte_carlo" and sch["below_0.9_m"] <= sch["below_0.5_m"] < 2000.0
    with (tmp_path / "out" / "airtime.csv").open() as f:
        airtime_rows = list(csv.DictReader(f))
    assert [r["cls"] for r in airtime_rows] == ["bsm"] + ["superframe"] * 6
    assert float(airtime_rows[0]["airtime_us"]) == airtimes(radio)[0]["airtime_us"]
