"""Reception by error rate (desim.net.error_reception, the "nist" model) on hand-worked scenes: the frame's
own faded power decides detection (an analytical Nakagami check), chunked SINR, receiver lock, preamble
competition, frame capture and the receiver floor."""

import numpy as np
import pytest
from scipy.special import gammaincc

from desim.config import ModelSpec
from tests.unit.net.harness import Harness, channel_cfg

C = 299_792_458.0
NOISE_DBM = -174 + 10 * np.log10(10e6) + 5.0  # thermal noise in 10 MHz + the harness's 5 dB noise figure


def fspl_db(d_m, f_hz=5.890e9):
    return 20 * np.log10(4 * np.pi * d_m * f_hz / C)


def distance_for_m(rx_dbm, tx_dbm=20.0, f_hz=5.890e9):
    """Free-space distance at which a tx_dbm frame arrives at rx_dbm."""
    return 10 ** ((tx_dbm - rx_dbm) / 20) * C / (4 * np.pi * f_hz)


def nist(detect_dbm=-82.0, **channel):
    return channel_cfg(reception=ModelSpec(type="nist", detect_dbm=detect_dbm), **channel)


def test_detection_uses_the_frame_s_faded_power_beyond_the_mean_power_range():
    # mean power 3 dB below the detection level: only fading lifts frames above it. With the SNR far above
    # what QPSK 1/2 needs, a frame is delivered iff its faded power reaches -82 dBm, which happens with
    # probability gammaincc(m, m x / W) under Nakagami-m (m = 0.75 beyond 80 m)
    d_m = distance_for_m(-85.0)
    cfg = nist(fading=ModelSpec(type="nakagami"))
    h = Harness([[0, 0], [d_m, 0]], cch=cfg)
    n = 3000
    for k in range(n):
        h.transmit_at(0.01 + k * 0.001, sender=1)
    h.kernel.run()
    delivered = sum(h.outcomes(k)["d0"] == "delivered" for k in range(n))
    p = gammaincc(0.75, 0.75 * 10 ** (-82 / 10) / 10 ** (-85 / 10))
    assert abs(delivered / n - p) < 3.29 * np.sqrt(p * (1 - p) / n)  # 99.9 % binomial interval
    assert delivered > 0 and {h.outcomes(k)["d0"] for k in range(n)} <= {"delivered", "below_sensitivity"}


def test_interference_counts_only_where_it_overlaps_the_frame():
    # a 13.9 dB reception with two 40 us interferers, one over its start and one over its end, each
    # 0.41 x the noise: one at a time the SINR is 12.4 dB, both at once it would be 11.3 dB
    signal_dbm = NOISE_DBM + 13.9
    interferer_dbm = NOISE_DBM + 10 * np.log10(0.41)
    h = Harness(
        [
            [0, 0],
            [distance_for_m(signal_dbm), 0],
            [-distance_for_m(interferer_dbm), 0],
            [0, distance_for_m(interferer_dbm)],
        ],
        cch=nist(detect_dbm=-100.0),
    )
    h.transmit_at(0.010, sender=1, mpdu_bytes=170)  # a BSM: 272 us
    h.transmit_at(0.010 - 20e-6, sender=2, duration_s=40e-6)
    h.transmit_at(0.010 + 272e-6 - 20e-6, sender=3, duration_s=40e-6)
    h.kernel.run()
    bsm = next(i for i, (tx, _, _) in enumerate(h.ended) if tx.frame.device == 1)
    tx, outcome, sinr_db = h.ended[bsm]
    d0 = list(tx.candidates).index(0)
    assert h.outcomes(bsm)["d0"] == "delivered"
    assert sinr_db[d0] == pytest.approx(12.4, abs=0.05)  # the worst chunk holds one interferer, not two


def test_a_receiver_locked_on_a_frame_loses_a_later_stronger_one():
    # d1 (200 m) starts first and d0 locks on it; d2 (20 m, 20 dB stronger) starts 50 us later: d0 stays
    # locked (no frame capture, ns-3.37's default), so it misses d2's frame although its SINR is ~20 dB
    # (receiver busy), and d1's frame is lost to d2's interference
    h = Harness([[0, 0], [200, 0], [-20, 0]], cch=nist())
    h.transmit_at(0.010, sender=1)
    h.transmit_at(0.010 + 50e-6, sender=2)
    h.kernel.run()
    first = next(i for i, (tx, _, _) in enumerate(h.ended) if tx.frame.device == 1)
    second = next(i for i, (tx, _, _) in enumerate(h.ended) if tx.frame.device == 2)
    assert h.outcomes(first)["d0"] == "collision" and h.outcomes(second)["d0"] == "receiver_busy"
    tx, _, sinr_db = h.ended[second]
    assert sinr_db[list(tx.candidates).index(0)] > 15.0  # lost to the lock, not to its SINR


def _pair(cfg, first_m, second_m, delay_s):
    """d0 hears d1 (first_m away, starting at 10 ms) and d2 (second_m away, delay_s later): their outcomes."""
    h = Harness([[0, 0], [first_m, 0], [-second_m, 0]], cch=cfg)
    h.transmit_at(0.010, sender=1)
    h.transmit_at(0.010 + delay_s, sender=2)
    h.kernel.run()
    by_sender = {tx.frame.device: i for i, (tx, _, _) in enumerate(h.ended)}
    return h.outcomes(by_sender[1])["d0"], h.outcomes(by_sender[2])["d0"]


@pytest.mark.parametrize("weak_first", [True, False])
def test_frames_starting_together_leave_the_lock_to_the_stronger(weak_first):
    # a same-slot collision: both preambles arrive within ns-3's 4 us detection window, so the receiver keeps
    # the stronger (20 dB above the other: decoded), whichever the medium processed first
    weak, strong = (200.0, 20.0) if weak_first else (20.0, 200.0)
    first, second = _pair(nist(), weak, strong, 0.0)
    assert (first, second) == (("collision", "delivered") if weak_first else ("delivered", "collision"))


def test_frames_starting_together_with_close_powers_are_both_lost():
    # 0.8 dB apart: the stronger's SNR against the other is below the 4 dB detection threshold, so neither
    # is detected (ns-3.37 drops every competing preamble when the strongest fails detection)
    assert _pair(nist(), 100.0, 110.0, 0.0) == ("collision", "collision")
    assert _pair(nist(), 100.0, 110.0, 3e-6) == ("collision", "collision")  # still inside the 4 us window


def test_capture_switches_to_a_much_stronger_frame_within_the_preamble():
    capture = channel_cfg(reception=ModelSpec(type="nist", capture_margin_db=5.0))
    assert _pair(capture, 200.0, 20.0, 20e-6) == ("collision", "delivered")  # 20 dB stronger, 20 us later
    assert _pair(capture, 200.0, 20.0, 40e-6) == ("collision", "receiver_busy")  # after the 32 us preamble
    assert _pair(capture, 100.0, 80.0, 20e-6) == ("collision", "receiver_busy")  # 1.9 dB: under the margin
    assert _pair(nist(), 200.0, 20.0, 20e-6) == ("collision", "receiver_busy")  # no capture by default


def test_frames_under_the_floor_are_not_interference():
    # a 10 dB reception and an interferer 3 dB under the noise over the whole frame: without a floor the
    # SINR is 10 - 10 log10(1 + 0.5) = 8.2 dB; with the floor above the interferer's power it stays 10 dB
    signal_dbm, interferer_dbm = NOISE_DBM + 10.0, NOISE_DBM - 3.0
    sinr = {}
    for floor in (None, interferer_dbm + 1.0):
        cfg = channel_cfg(reception=ModelSpec(type="nist", detect_dbm=-100.0, floor_dbm=floor))
        h = Harness([[0, 0], [distance_for_m(signal_dbm), 0], [-distance_for_m(interferer_dbm), 0]], cch=cfg)
        h.transmit_at(0.010, sender=1)
        h.transmit_at(0.010 - 10e-6, sender=2, mpdu_bytes=300)
        h.kernel.run()
        i = next(i for i, (tx, _, _) in enumerate(h.ended) if tx.frame.device == 1)
        tx, _, sinr_db = h.ended[i]
        sinr[floor] = sinr_db[list(tx.candidates).index(0)]
    assert sinr[None] == pytest.approx(10.0 - 10 * np.log10(1.5), abs=0.02)
    assert sinr[interferer_dbm + 1.0] == pytest.approx(10.0, abs=0.02)


class _WithoutCompiledForm:
    """A reception model seen without its compiled tables: the medium decodes by its array path."""

    def __init__(self, model):
        self._model = model

    def __getattr__(self, name):
        if name == "compiled_tables":
            raise AttributeError(name)
        return getattr(self._model, name)


def _contended(g_seed: int, capture_margin_db, compiled: bool):
    """800 frames of random sizes from 40 devices in 0.2 s, Nakagami fading, the ns3_table model: the ended
    frames (outcomes, lowest SINRs) and the channel's stream after them."""
    g = np.random.default_rng(g_seed)
    reception = ModelSpec(type="ns3_table", detect_dbm=-95.0, capture_margin_db=capture_margin_db)
    cfg = channel_cfg(
        pathloss=ModelSpec(type="log_distance", exponent=2.7),
        fading=ModelSpec(type="nakagami"),
        reception=reception,
    )
    h = Harness(g.uniform(0.0, 600.0, (40, 2)), cch=cfg, mac="edca")
    channel = h.channels["cch"]
    if not compiled:
        channel.reception = _WithoutCompiledForm(channel.reception)
    for t_s in np.sort(g.uniform(0.0, 0.2, 800)):
        h.transmit_at(float(t_s), sender=int(g.integers(0, 40)), mpdu_bytes=int(g.integers(60, 500)))
    h.kernel.run()
    return h.ended, channel.rng.random()


@pytest.mark.parametrize("capture_margin_db", [None, 5.0])
def test_the_compiled_decoding_decides_as_the_array_path(capture_margin_db):
    """Every frame of a contended channel decoded in the compiled end pass (desim.net.air_core.end_frame)
    and by the array path (error_reception.decode_at_end): the same outcomes, lowest SINRs and draws (the
    stream left in the same state), alone on the air and overlapped."""
    a, a_next = _contended(5, capture_margin_db, compiled=True)
    b, b_next = _contended(5, capture_margin_db, compiled=False)
    assert len(a) == len(b) == 800 and a_next == b_next
    outcomes = set()
    for (x, x_outcome, x_sinr), (y, y_outcome, y_sinr) in zip(a, b, strict=True):
        assert x.t_start_s == y.t_start_s and np.array_equal(x.candidates, y.candidates)
        assert np.array_equal(x_outcome, y_outcome) and np.array_equal(x_sinr, y_sinr)
        outcomes.update(x_outcome.tolist())
    assert len(outcomes) >= 5, outcomes  # delivered, collisions, fading, busy receivers, below sensitivity
