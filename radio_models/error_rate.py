"""OFDM error rates of the 802.11p modes: the NIST model (Pei & Pederson, "Validation of OFDM error rate
model in ns-3", 2010; ns-3 NistErrorRateModel, Veins NistErrorRate).

Per chunk of constant SINR: the uncoded bit error rate of the mode's constellation on AWGN, then the
union bound of the Viterbi-decoded convolutional code (K = 7, generators 133/171, punctured to 2/3 and
3/4) on the first error event probability, P_u = sum_d a_d P_d with P_d ~ D^d, D = sqrt(4 p (1 - p))
[distance spectra: Frenger, Orten & Ottosson 1999 (1/2); Haccoun & Begin 1989 (2/3, 3/4)], and the chunk
succeeds with (1 - min(P_u, 1))^bits. A frame succeeds if every chunk does (product over chunks); its
PLCP header (SIGNAL, 24 bits) goes at the base mode (BPSK 1/2), the rest at the data rate
[IEEE 802.11-2016 17.3.4].
"""

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
from scipy.special import erfc

from radio_models import compiled
from radio_models.phy80211p import RATES_MBPS, rate_index, scalar_lookup
from radio_models.registry import model
from radio_models.validate import Model, real

MODES = (
    ("bpsk", 2),
    ("bpsk", 4),
    ("qpsk", 2),
    ("qpsk", 4),
    ("16qam", 2),
    ("16qam", 4),
    ("64qam", 3),
    ("64qam", 4),
)
"""Per rate of RATES_MBPS (3..27 Mb/s in 10 MHz): constellation and code (2: rate 1/2, 3: 2/3, 4: 3/4)
[IEEE 802.11-2016 Table 17-4]."""
SIGNAL_BITS = 24
"""PLCP SIGNAL field, sent at BPSK 1/2 [IEEE 802.11-2016 17.3.4]."""
_SPECTRA = {
    2: (10, 2, 0.5, (36, 211, 1404, 11633, 77433, 502690, 3322763, 21292910, 134365911)),
    3: (6, 1, 1.0 / 4, (3, 70, 285, 1276, 6160, 27128, 117019, 498860, 2103891, 8784123)),
    4: (5, 1, 1.0 / 6, (42, 201, 1492, 10469, 62935, 379644, 2253373, 13073811, 75152755, 428005675)),
}
"""Code -> (free distance, distance step, weight, a_d): the union bound's terms (K = 7 code; rate 1/2:
only even distances, weight 1/2; punctured 2/3 and 3/4: weight 1 / (2 b), b = 2, 3, as the NIST model)."""


def uncoded_ber(constellation: str, snr) -> np.ndarray:
    """Bit error rate on AWGN at linear SNR (per symbol over the channel bandwidth) [Pei & Pederson 2010]."""
    snr = np.asarray(snr, dtype=float)
    if constellation == "bpsk":
        return 0.5 * erfc(np.sqrt(snr))
    if constellation == "qpsk":
        return 0.5 * erfc(np.sqrt(snr / 2.0))
    if constellation == "16qam":
        return 0.75 * 0.5 * erfc(np.sqrt(snr / 10.0))
    return 7.0 / 12.0 * 0.5 * erfc(np.sqrt(snr / 42.0))


def coded_error_event(ber, code: int) -> np.ndarray:
    """Union bound on the Viterbi decoder's first error event probability for bit error rate `ber`."""
    free, step, weight, spectrum = _SPECTRA[code]
    p = np.asarray(ber, dtype=float)
    d = np.sqrt(4.0 * p * (1.0 - p))
    total = np.zeros_like(d)
    for i, a in enumerate(spectrum):
        total += a * d ** (free + step * i)
    return np.minimum(weight * total, 1.0)


def chunk_success(sinr_db, bits, rate_mbps) -> np.ndarray:
    """Probability that `bits` bits at `rate_mbps` all decode at SINR `sinr_db` (arrays broadcast)."""
    constellation, code = MODES[int(rate_index(rate_mbps))]
    snr = np.power(10.0, np.asarray(sinr_db, dtype=float) / 10.0)
    pe = coded_error_event(uncoded_ber(constellation, snr), code)
    return np.power(1.0 - pe, np.asarray(bits, dtype=float))


@dataclass(frozen=True, kw_only=True)
class ErrorRateModel(Model):
    """A reception model that decides by error rate: preamble detection, then chunk success rates
    (desim.net.error_reception uses `detected` at a frame's start and `chunk_success` per chunk)."""

    detect_dbm: float = real(-82.0)
    detect_snr_db: float = real(4.0)
    capture_margin_db: float | None = real(None, ge=0.0)
    """Frame capture: a receiver locked on a frame switches to one that starts within that frame's
    preamble and is this much stronger (ns-3.37 SimpleFrameCaptureModel Margin 5 dB); None: no capture
    (ns-3.37's default)."""
    floor_dbm: float | None = real(None)
    """Frames weaker than this at a receiver are not seen at all: no detection, no interference, no CCA
    energy (ns-3.37 YansWifiChannel drops them below RxSensitivity, -101 dBm per 20 MHz: -104 dBm in
    10 MHz); None: every frame counts."""
    reference_bytes: float = real(236.0, gt=0.0)
    """Frame size of the no-interference decision `received` (the ns-3 reference's 236 B frame)."""

    def detected(self, rx_power_dbm, snr_db) -> np.ndarray:
        """Preamble detection by the two thresholds (the medium's compiled lock pass applies the same ones,
        desim.net.error_reception._lock: a model detecting otherwise must change both)."""
        return (np.asarray(rx_power_dbm) >= self.detect_dbm) & (np.asarray(snr_db) >= self.detect_snr_db)

    def chunk_success(self, sinr_db, bits, rate_mbps) -> np.ndarray:
        raise NotImplementedError

    def frame_success(self, sinr_db, payload_bits, rate_mbps) -> np.ndarray:
        """Success probability of a frame at one SINR: header at BPSK 1/2 and payload at the data rate."""
        header = self.chunk_success(sinr_db, SIGNAL_BITS, RATES_MBPS[0])
        return header * self.chunk_success(sinr_db, payload_bits, rate_mbps)

    def received(self, rx_power_dbm, sinr_db, rate_mbps) -> np.ndarray:
        """Detected, and a reference_bytes frame at least as likely received as lost (curves, contract)."""
        power, sinr, rate = np.broadcast_arrays(rx_power_dbm, sinr_db, rate_mbps)
        ok = np.array(self.detected(power, sinr), ndmin=1)
        sinr, rate = sinr.reshape(ok.shape), rate.reshape(ok.shape)
        bits = 16 + 8 * self.reference_bytes + 6  # SERVICE + PSDU + tail [IEEE 802.11-2016 17.3.5]
        for r in np.unique(rate):
            at = rate == r
            ok[at] &= self.frame_success(sinr[at], bits, float(r)) >= 0.5
        return ok.reshape(power.shape)


@model("reception", "nist")
class NistErrorRate(ErrorRateModel):
    """A frame is detected if its power reaches detect_dbm and its SNR detect_snr_db (ns-3.37
    ThresholdPreambleDetectionModel MinimumRssi -82 dBm, Threshold 4 dB), then decoded with the NIST
    error rate of its chunks (module docstring)."""

    def chunk_success(self, sinr_db, bits, rate_mbps) -> np.ndarray:
        return chunk_success(sinr_db, bits, rate_mbps)


_NS3_TABLE = Path(__file__).with_name("ns3_table_log_success_per_bit.txt")
"""ln(success) per bit of ns-3.37's TableBasedErrorRateModel (its default) for 1910- and 24-bit chunks,
by rate and SINR (0.05 dB steps, -5..30 dB), from benchmarks/validation/ns3_error_rates.cc (log)."""


LN_SUCCESS_FLOOR = -50.0
"""ln success per bit is floored here (success 0 for any chunk beyond a bit, no underflow to -inf)."""


@cache
def _ns3_table() -> dict[float, tuple[np.ndarray, np.ndarray]]:
    """rate -> (SINR dB, ln success per bit, floored at LN_SUCCESS_FLOOR): of 1910-bit chunks, of 24-bit
    ones where those underflow."""
    data = np.loadtxt(_NS3_TABLE)
    per_bit = np.maximum(np.where(data[:, 2] > -1e299, data[:, 2], data[:, 3]), LN_SUCCESS_FLOOR)
    return {rate: (data[data[:, 0] == rate, 1], per_bit[data[:, 0] == rate]) for rate in RATES_MBPS}


@model("reception", "ns3_table")
class Ns3TableErrorRate(ErrorRateModel):
    """ns-3.37's default error rate (TableBasedErrorRateModel: AWGN tables of link simulations, Patidar et
    al., WNS3 2017) as it behaves: success = exp(bits x g(SINR)), g tabulated from ns-3 for 1910-bit
    chunks (24-bit ones where those underflow) and interpolated linearly (ln success per bit varies by
    about 1 % over 24..1910 bits); 1 above 30 dB, 0 below -5 dB. Detection as the NIST model."""

    def _table(self, rate_mbps) -> tuple[np.ndarray, np.ndarray]:
        table = _ns3_table()
        return scalar_lookup(table, rate_mbps) or table[float(RATES_MBPS[int(rate_index(rate_mbps))])]

    def chunk_success(self, sinr_db, bits, rate_mbps) -> np.ndarray:
        snr_db, per_bit = self._table(rate_mbps)
        g = np.interp(np.asarray(sinr_db, dtype=float), snr_db, per_bit, left=LN_SUCCESS_FLOOR, right=0.0)
        return np.exp(np.asarray(bits, dtype=float) * g)

    def frame_success(self, sinr_db, payload_bits, rate_mbps) -> np.ndarray:
        """ErrorRateModel.frame_success; SINRs in a 1-d array in one compiled pass (the same values)."""
        sinr_db = np.asarray(sinr_db, dtype=float)
        if sinr_db.ndim != 1 or np.ndim(payload_bits) != 0:
            return super().frame_success(sinr_db, payload_bits, rate_mbps)
        return compiled.table_frame_success(
            sinr_db, float(SIGNAL_BITS), float(payload_bits), *self.compiled_tables(rate_mbps)
        )

    def compiled_tables(self, rate_mbps) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        """The base rate's and rate_mbps's tables and the floor: radio_models.compiled.table_success's
        arguments after the bits (a frame's success in compiled code)."""
        return *self._table(RATES_MBPS[0]), *self._table(rate_mbps), LN_SUCCESS_FLOOR
