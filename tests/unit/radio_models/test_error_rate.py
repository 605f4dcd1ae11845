"""The NIST OFDM error-rate model: uncoded BERs against textbook values, the coded chunk success, the
frame decision (header at the base mode), and its registration as a reception model."""

from pathlib import Path

import numpy as np
import pytest

import radio_models
from radio_models.contract import agree
from radio_models.error_rate import SIGNAL_BITS, chunk_success, coded_error_event, uncoded_ber
from radio_models.phy80211p import RATES_MBPS


def db(x):
    return 10.0 ** (x / 10.0)


@pytest.mark.parametrize(
    ("constellation", "snr_db", "ber"),
    [
        ("bpsk", 9.59, 1.0e-5),  # BPSK: 1e-5 at Eb/N0 = 9.6 dB (Proakis, Digital Communications, Fig. 5.2-4)
        ("qpsk", 12.6, 1.0e-5),  # QPSK: the same Eb/N0, 2 bits per symbol: Es/N0 3 dB higher
        ("bpsk", 0.0, 0.0786),  # Q(sqrt(2)) = 0.0786 (standard normal table)
    ],
)
def test_uncoded_bit_error_rates_match_textbook_values(constellation, snr_db, ber):
    assert uncoded_ber(constellation, db(snr_db)) == pytest.approx(ber, rel=0.05)


def test_higher_order_constellations_need_more_snr_for_the_same_ber():
    snr = db(np.linspace(5.0, 30.0, 251))  # the approximations hold from moderate SNR on
    curves = [uncoded_ber(c, snr) for c in ("bpsk", "qpsk", "16qam", "64qam")]
    for low, high in zip(curves, curves[1:], strict=False):
        assert np.all(high >= low)


def test_coding_gain_and_code_rate_order():
    p = np.array([1e-3, 1e-2])
    half, two_thirds, three_quarters = (coded_error_event(p, code) for code in (2, 3, 4))
    assert np.all(half < p)  # the code corrects errors at these rates
    assert np.all(half < two_thirds) and np.all(two_thirds < three_quarters)  # punctured codes are weaker


def test_chunk_success_falls_with_length_and_rises_with_sinr():
    sinr_db = np.linspace(0.0, 30.0, 61)
    for rate in RATES_MBPS:
        short, long = chunk_success(sinr_db, 100, rate), chunk_success(sinr_db, 2000, rate)
        assert np.all(long <= short + 1e-15) and np.all(np.diff(long) >= -1e-15)
        assert long[0] < 0.5 < long[-1]  # every mode goes from lost to received over 0..30 dB
    # a 236 B frame at QPSK 1/2 (6 Mb/s in 10 MHz) is received half the time near 6 dB, well below
    # the 13 dB step threshold (IEEE 802.11 minimum sensitivity - (-95 dBm)) of the `sinr` model
    assert chunk_success(5.9, 16 + 8 * 236 + 6, 6.0) == pytest.approx(0.5, abs=0.1)


def test_the_nist_reception_model_detects_then_decodes():
    nist = radio_models.create("nist")
    assert not nist.received(-83.0, 30.0, 6.0)  # below the preamble-detection power
    assert not nist.received(-60.0, 3.0, 6.0)  # below the detection SNR
    assert nist.received(-60.0, 10.0, 6.0) and not nist.received(-60.0, 5.0, 6.0)
    bits = 16 + 8 * 236 + 6
    both = nist.frame_success(6.5, bits, 6.0)
    assert both == pytest.approx(chunk_success(6.5, SIGNAL_BITS, 3.0) * chunk_success(6.5, bits, 6.0))
    assert radio_models.kind_of("nist") == "reception"


def test_chunk_success_matches_ns3_nist_error_rate_model():
    # ns-3.37 (Debian libns3-dev) NistErrorRateModel::GetChunkSuccessRate for every 10 MHz OFDM mode,
    # SINR -2..26 dB, 24 / 500 / 1910 bits (benchmarks/validation/ns3_error_rates.cc nist)
    ns3 = np.loadtxt(Path(__file__).with_name("data") / "ns3_nist_chunk_success.txt")
    ours = np.array([chunk_success(sinr_db, bits, rate) for rate, sinr_db, bits, _ in ns3])
    np.testing.assert_allclose(ours, ns3[:, 3], rtol=0, atol=1e-12)


def test_ns3_table_model_reproduces_ns3_table_based_error_rate_model():
    # ns-3.37 TableBasedErrorRateModel::GetChunkSuccessRate (its default error model) for every 10 MHz mode,
    # SINR -2..26 dB, 24 / 500 / 1910 bits (ns3_error_rates.cc table); desim tabulates ln(success) per bit
    ns3 = np.loadtxt(Path(__file__).with_name("data") / "ns3_table_chunk_success.txt")
    table = radio_models.create("ns3_table")
    ours = np.array([table.chunk_success(sinr_db, bits, rate) for rate, sinr_db, bits, _ in ns3])
    exact = ns3[:, 2] == 1910
    np.testing.assert_allclose(ours[exact], ns3[exact, 3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours[~exact], ns3[~exact, 3], rtol=0, atol=0.01)  # ln per bit: ~1 % spread
    # ns-3's tables need about 3 dB less SINR than NIST for a 236 B frame at QPSK 1/2
    assert table.chunk_success(3.0, 1910, 6.0) > 0.5 > chunk_success(3.0, 1910, 6.0)


def test_ns3_table_compiled_frame_success_equals_numpy_interpolation():
    """The table model's compiled frame success (radio_models.compiled.table_success, also what the medium's
    compiled decoding uses) gives np.interp + np.exp's values bit for bit: random SINRs across and beyond
    the table, its exact grid points, NaN and infinities, at every rate and several frame sizes."""
    from radio_models.error_rate import LN_SUCCESS_FLOOR, _ns3_table

    model = radio_models.create("ns3_table")
    g = np.random.default_rng(3)
    grid = _ns3_table()[6.0][0]
    sinr = np.concatenate(
        (g.uniform(-12.0, 38.0, 20_000), grid, grid[:50] + 1e-12, [np.nan, np.inf, -np.inf])
    )

    def reference(s, bits, rate):
        xp, fp = _ns3_table()[float(rate)]
        return np.exp(np.asarray(bits, float) * np.interp(s, xp, fp, left=LN_SUCCESS_FLOOR, right=0.0))

    for rate in RATES_MBPS:
        for bits in (24.0, 1234.0, 8 * 236 + 22):
            expected = reference(sinr, SIGNAL_BITS, RATES_MBPS[0]) * reference(sinr, bits, rate)
            assert agree(
                model.frame_success(sinr, bits, rate), expected
            )  # numpy's exp: radio_models.contract
