"""The error-rate models against PER-vs-SNR points published outside desim (not ns-3's program output).

A frame's PER is 1 - frame_success(SNR, SERVICE + 8 x PSDU + tail bits, rate) at constant SNR (AWGN):
its SIGNAL field at BPSK 1/2 and the rest at the rate, as ErrorRateModel.frame_success. We compare the
SNR at which that PER is 10 %, for the frame length each source published.

[P17] R. Patidar, S. Roy, T. R. Henderson, A. Chandramohan, "Link-to-System Mapping for ns-3 Wi-Fi OFDM
      Error Models", Workshop on ns-3 (WNS3) 2017, doi:10.1145/3067665.3067671: AWGN link simulations of
      PER vs SNR ("a commercial link simulator with Wi-Fi support"), published as the tables
      AwgnErrorTableBcc1458 and AwgnErrorTableBcc32 (PSDU 1458 and 32 bytes, 0.5 dB steps) of ns-3's
      src/wifi/model/reference/error-rate-tables.cc
      (https://www.nsnam.org/doxygen/d6/d45/error-rate-tables_8cc_source.html). MCS 0..6 are BPSK 1/2,
      QPSK 1/2, QPSK 3/4, 16-QAM 1/2, 16-QAM 3/4, 64-QAM 2/3, 64-QAM 3/4: the 10 MHz modes 3, 6, 9, 12,
      18, 24, 27 Mb/s (ns-3 TableBasedErrorRateModel::GetMcsForMode); BPSK 3/4 (4.5 Mb/s) has no table.
[STD] IEEE Std 802.11-2016, 17.3.10.2 (receiver minimum input sensitivity), Table 17-18, 10 MHz channel
      spacing: PER < 10 % for a 1000-octet PSDU at -85, -84, -82, -80, -77, -73, -69, -68 dBm (3..27 Mb/s),
      levels that assume a 10 dB noise figure and a 5 dB implementation margin (IEEE Std 802.11a-1999,
      17.3.10.1: "NF of 10 dB and 5 dB implementation margins are assumed"). With noise over the whole
      channel, as IEEE 802.11-03/845r1 (Mahadevappa, ten Brink) works sensitivity out, "(-174+73+10+5)dBm
      + Es/N0" in 20 MHz, the SNR an ideal receiver needs is S_min - (-174 + 70 + 10) - 5 = S_min + 89 dB.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

import radio_models

SERVICE_TAIL_BITS = 16 + 6  # SERVICE and tail around the PSDU [IEEE 802.11-2016 17.3.5]
PER = 0.1

# [P17] the published (SNR dB, PER) points bracketing PER = 10 %, by 10 MHz rate (Mb/s)
P17_1458 = {
    3.0: ((0.5, 0.29080), (1.0, 0.06630)),  # MCS 0, BPSK 1/2
    6.0: ((3.5, 0.30080), (4.0, 0.07280)),  # MCS 1, QPSK 1/2
    9.0: ((6.0, 0.30100), (6.5, 0.06760)),  # MCS 2, QPSK 3/4
    12.0: ((9.5, 0.14190), (10.0, 0.03740)),  # MCS 3, 16-QAM 1/2
    18.0: ((12.5, 0.18260), (13.0, 0.04650)),  # MCS 4, 16-QAM 3/4
    24.0: ((17.0, 0.10580), (17.5, 0.03340)),  # MCS 5, 64-QAM 2/3
    27.0: ((18.0, 0.20910), (18.5, 0.06390)),  # MCS 6, 64-QAM 3/4
}
P17_32 = {
    3.0: ((-0.5, 0.12540), (0.0, 0.03440)),
    6.0: ((2.5, 0.11820), (3.0, 0.03640)),
    9.0: ((5.0, 0.11710), (5.5, 0.03390)),
    12.0: ((8.0, 0.10800), (8.5, 0.03810)),
    18.0: ((11.0, 0.15720), (11.5, 0.05420)),
    24.0: ((15.0, 0.15750), (15.5, 0.06460)),
    27.0: ((16.5, 0.11450), (17.0, 0.04610)),
}
# [STD] Table 17-18, 10 MHz: minimum sensitivity (dBm) by rate (Mb/s), 1000-octet PSDU
STD_SENSITIVITY_DBM = {3.0: -85, 4.5: -84, 6.0: -82, 9.0: -80, 12.0: -77, 18.0: -73, 24.0: -69, 27.0: -68}
STD_PSDU_BYTES = 1000
STD_NOISE_DBM = -174.0 + 10.0 * np.log10(10e6) + 10.0  # kT, 10 MHz, NF 10 dB: -94 dBm
STD_MARGIN_DB = 5.0


def published_snr_at_per(points) -> float:
    """SNR of PER = 10 % between two published points, ln PER linear in dB (the waterfall's shape)."""
    (s0, p0), (s1, p1) = points
    return s0 + (s1 - s0) * (np.log(p0) - np.log(PER)) / (np.log(p0) - np.log(p1))


def std_snr(rate: float) -> float:
    """The ideal-receiver SNR at PER 10 % implied by the standard: S_min - noise - margin (S_min + 89)."""
    return STD_SENSITIVITY_DBM[rate] - STD_NOISE_DBM - STD_MARGIN_DB


def desim_snr_at_per(name: str, rate: float, psdu_bytes: int) -> float:
    """SNR (dB) at which the model loses 10 % of psdu_bytes frames at `rate`."""
    model = radio_models.create(name)
    bits = SERVICE_TAIL_BITS + 8 * psdu_bytes
    return brentq(lambda s: 1.0 - float(model.frame_success(s, bits, rate)) - PER, -6.0, 29.9, xtol=1e-4)


def test_the_published_points_bracket_ten_percent():
    for table in (P17_1458, P17_32):
        for (s0, p0), (s1, p1) in table.values():
            assert s1 - s0 == 0.5 and p0 > PER > p1
    assert std_snr(3.0) == pytest.approx(4.0) and std_snr(27.0) == pytest.approx(21.0)


# ns3_table vs [P17], 0.25 dB: two ways of interpolating between points 0.5 dB apart (ln PER or PER
# linear in dB) differ by <= 0.07 dB; SIGNAL + SERVICE + tail move the 32 B frames by <= 0.08 dB. The
# 1458 B table is a separate link simulation that ns3_table never uses: ns-3 (so desim) decodes chunks
# under 400 B, as its 1910-bit ones, with the 32 B table scaled per bit. Adjacent modes are >= 1.29 dB apart.
@pytest.mark.parametrize(("psdu_bytes", "table"), [(1458, P17_1458), (32, P17_32)])
@pytest.mark.parametrize("rate", sorted(P17_1458))
def test_ns3_table_matches_the_published_link_simulations(psdu_bytes, table, rate):
    published = published_snr_at_per(table[rate])
    assert desim_snr_at_per("ns3_table", rate, psdu_bytes) == pytest.approx(published, abs=0.25)


# nist vs [P17]: a known disagreement, not a tolerance: the NIST union bound needs 3.1 (BPSK 1/2, QPSK 1/2)
# to 4.3 dB (64-QAM) more SNR than the link simulations at 1458 B; strict, so that closing the gap shows.
# Whether [P17]'s SNR is over the channel or the 52 used of 64 subcarriers is not stated with the tables;
# that could explain at most 10 log10(64 / 52) = 0.9 dB of it.
@pytest.mark.xfail(strict=True, reason="NIST needs 3.1-4.3 dB more SNR than [P17]'s link simulations")
@pytest.mark.parametrize("rate", sorted(P17_1458))
def test_nist_within_1_db_of_the_published_link_simulations(rate):
    published = published_snr_at_per(P17_1458[rate])
    assert desim_snr_at_per("nist", rate, 1458) == pytest.approx(published, abs=1.0)


# nist vs [STD], 1 dB: the table is in whole dBm (+-0.5 dB) and the standard does not say how its required
# SNRs were rounded to them. NIST is 0.15 dB off at BPSK 1/2 and QPSK 1/2 (the V2X control-channel
# rates), 0.7 and 0.5 dB at QPSK 3/4 and 16-QAM 3/4; 1.2-1.7 dB more at the four others (strict xfail).
NIST_OVER_STD = {4.5: 1.73, 12.0: 1.38, 24.0: 1.23, 27.0: 1.49}


@pytest.mark.parametrize(
    "rate",
    [
        pytest.param(r, marks=pytest.mark.xfail(strict=True, reason=f"NIST needs {NIST_OVER_STD[r]} dB more"))
        if r in NIST_OVER_STD
        else r
        for r in sorted(STD_SENSITIVITY_DBM)
    ],
)
def test_nist_within_1_db_of_the_standards_implied_snr(rate):
    assert desim_snr_at_per("nist", rate, STD_PSDU_BYTES) == pytest.approx(std_snr(rate), abs=1.0)


def test_nist_over_the_standard_where_it_disagrees():
    # the recorded gaps of the xfails above, to 0.05 dB, so that they stay true
    for rate, gap in NIST_OVER_STD.items():
        assert desim_snr_at_per("nist", rate, STD_PSDU_BYTES) - std_snr(rate) == pytest.approx(gap, abs=0.05)


# ns3_table vs [STD]: a bound, the requirement a receiver with 5 dB of implementation loss must meet; the
# ideal link simulations meet it with 2.1 (BPSK 3/4: ns-3's Yans fallback) to 3.4 dB (64-QAM 2/3) to spare.
@pytest.mark.parametrize("rate", sorted(STD_SENSITIVITY_DBM))
def test_ns3_table_meets_the_standards_sensitivity(rate):
    assert desim_snr_at_per("ns3_table", rate, STD_PSDU_BYTES) <= std_snr(rate)
