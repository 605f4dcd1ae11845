import numpy as np
import pytest

from desim.config import ModelSpec
from desim.net.devices import ALTERNATING, CONTINUOUS
from radio_models import airtime_s, nakagami_reception_probability
from tests.unit.net.harness import Harness, channel_cfg

C = 299_792_458.0


def fspl_db(d_m, f_hz):
    return 20 * np.log10(4 * np.pi * d_m * f_hz / C)


def test_received_power_is_tx_power_minus_free_space_loss():
    h = Harness([[0, 0], [100, 0], [0, 250]])
    h.transmit_at(0.01, sender=0)
    h.kernel.run()
    tx, outcome, sinr_db = h.ended[0]
    expected = 20.0 - fspl_db(np.array([100.0, 250.0]), 5.890e9)  # channel 178: 5.890 GHz, 20 dBm
    np.testing.assert_allclose(tx.rx_power_dbm, expected, atol=1e-9)
    assert h.outcomes() == {"d1": "delivered", "d2": "delivered"}
    noise_dbm = -174 + 10 * np.log10(10e6) + 5.0  # thermal noise in 10 MHz + 5 dB noise figure
    np.testing.assert_allclose(sinr_db, expected - noise_dbm, atol=1e-6)
    assert tx.t_end_s - tx.t_start_s == pytest.approx(184e-6)  # 100 B at 6 Mb/s: 40 + 18 * 8 us


def test_overlapping_frames_at_similar_power_collide_and_a_much_stronger_one_is_captured():
    # receiver d0 in the middle; d1 and d2 both 100 m away send at the same instant
    h = Harness([[0, 0], [-100, 0], [100, 0], [10, 0]])
    h.transmit_at(0.01, sender=1)
    h.transmit_at(0.01, sender=2)
    h.kernel.run()
    assert h.outcomes(0)["d0"] == "collision" and h.outcomes(1)["d0"] == "collision"
    # d3 sits 10 m from d0: d1's frame at d3 (110 m) is 21 dB weaker than... d3 hears d1 (110 m) vs d2 (90 m):
    # 20 log10(110/90) = 1.7 dB apart -> both lost at d3 too (SINR threshold 13 dB at 6 Mb/s)
    assert h.outcomes(0)["d3"] == "collision"
    h2 = Harness([[0, 0], [-10, 0], [300, 0]])
    h2.transmit_at(0.01, sender=1)  # 10 m away: 29.5 dB stronger than the 300 m sender
    h2.transmit_at(0.01, sender=2)
    h2.kernel.run()
    assert h2.outcomes(0)["d0"] == "delivered"  # captured: SINR ~ 29.5 dB >= 13 dB
    assert h2.outcomes(1)["d0"] == "collision"


def test_a_receiver_that_is_transmitting_loses_the_frame_half_duplex():
    h = Harness([[0, 0], [50, 0]])
    h.transmit_at(0.01, sender=0)
    h.transmit_at(0.01 + 50e-6, sender=1)
    h.kernel.run()
    assert h.outcomes(0) == {"d1": "half_duplex"} and h.outcomes(1) == {"d0": "half_duplex"}


def test_alternating_receiver_misses_cch_frames_sent_in_the_sch_interval():
    # d1 alternates (1609.4: CCH 0..50 ms, SCH 50..100 ms, 4 ms guards); d2 listens continuously
    h = Harness([[0, 0], [50, 0], [0, 50]], access=[CONTINUOUS, ALTERNATING, CONTINUOUS])
    h.transmit_at(0.020, sender=0)  # inside the CCH interval
    h.transmit_at(0.070, sender=0)  # inside the SCH interval
    h.transmit_at(0.102, sender=0)  # inside the next CCH guard (100..104 ms)
    h.kernel.run()
    assert h.outcomes(0) == {"d1": "delivered", "d2": "delivered"}
    assert h.outcomes(1) == {"d1": "channel_interval", "d2": "delivered"}
    assert h.outcomes(2) == {"d1": "channel_interval", "d2": "delivered"}


def test_unit_disk_range_and_below_sensitivity():
    cch = channel_cfg(178, pathloss=ModelSpec(type="unit_disk", range_m=100.0), candidate_range_m=1000.0)
    h = Harness([[0, 0], [99, 0], [150, 0]], cch=cch)
    h.transmit_at(0.01, sender=0)
    h.kernel.run()
    assert h.outcomes() == {"d1": "delivered", "d2": "out_of_range"}
    # free space at 20 dBm: -92 dBm sensitivity is reached at 10^((20 + 92 - FSPL(1 m)) / 20) m ~ 1.6 km,
    # but the SINR model needs SNR >= 13 dB over a -99 dBm floor: mean power >= -86 dBm -> ~ 800 m
    h = Harness([[0, 0], [700, 0], [900, 0]])
    h.transmit_at(0.01, sender=0)
    h.kernel.run()
    assert h.outcomes() == {"d1": "delivered", "d2": "below_sensitivity"}


@pytest.mark.parametrize("distance_m", [60.0, 150.0, 400.0])
def test_nakagami_pdr_matches_the_closed_form(distance_m):
    sens_dbm = -85.0
    cch = channel_cfg(
        178,
        fading=ModelSpec(type="nakagami"),
        reception=ModelSpec(type="sensitivity", sensitivity_dbm=sens_dbm),
    )
    h = Harness([[0, 0], [distance_m, 0]], cch=cch, seed=3)
    n = 3000
    for k in range(n):
        h.transmit_at(0.001 + k * 0.001, sender=0)
    h.kernel.run()
    delivered = sum(h.outcomes(i)["d1"] == "delivered" for i in range(n))
    mean_mw = 10 ** ((20.0 - fspl_db(distance_m, 5.890e9)) / 10)
    m = 1.5 if distance_m < 80 else 0.75  # Veins defaults
    p = float(nakagami_reception_probability(m, 10 ** (sens_dbm / 10), mean_mw))
    assert abs(delivered / n - p) <= 4 * np.sqrt(p * (1 - p) / n) + 1e-9


def test_channel_busy_time_is_the_union_of_sensed_frames():
    h = Harness([[0, 0], [100, 0], [5000, 0]])
    for k in range(5):
        h.transmit_at(0.01 * (k + 1), sender=0)
    h.transmit_at(0.01 + 100e-6, sender=0, duration_s=184e-6)  # overlaps the first: counted once
    h.kernel.run()
    ch = h.channels["cch"]
    first_end = 0.01 + 184e-6
    expected = 4 * 184e-6 + (0.01 + 100e-6 + 184e-6 - 0.01)  # union of the two overlapping frames
    assert ch.busy_s[1] == pytest.approx(expected, abs=1e-12) and first_end < 0.01 + 100e-6 + 184e-6
    assert ch.busy_s[2] == 0.0  # 5 km away: never above the -85 dBm CCA threshold


def test_mac_waits_aifs_plus_backoff_and_alternating_senders_wait_for_their_interval():
    h = Harness([[0, 0], [50, 0]], access=[CONTINUOUS, ALTERNATING])
    h.macs["cch"].enqueue(h.frame(0, "cch", ac="AC_VO"))
    h.kernel.run()
    start = h.ended[0][0].t_start_s
    assert 58e-6 - 1e-9 <= start <= 58e-6 + 3 * 13e-6 + 1e-9  # AIFS[VO] = 32 + 2*13 us; CWmin 3
    h = Harness([[0, 0], [50, 0]], access=[ALTERNATING, CONTINUOUS])

    def later(_e):
        h.macs["cch"].enqueue(h.frame(0, "cch", mpdu_bytes=400))

    # 400 B at 6 Mb/s: 40 + 8 * ceil(3222 / 48) = 584 us; ready at 0.0495 + AIFS it would end after 50 ms
    h.kernel.at(0.0495).callbacks.append(later)
    h.kernel.run()
    assert h.ended[0][0].t_start_s == pytest.approx(0.104)  # the next CCH interval, after its 4 ms guard


def test_mac_defers_while_the_medium_is_busy_and_drops_beyond_the_queue_limit():
    h = Harness([[0, 0], [50, 0]])
    h.transmit_at(0.0, sender=1, duration_s=0.005)  # a long frame from the neighbour

    def enqueue(_e):
        for _ in range(6):
            h.macs["cch"].enqueue(h.frame(0))

    h.kernel.at(0.001).callbacks.append(enqueue)
    h.kernel.run()
    starts = sorted(tx.t_start_s for tx, _, _ in h.ended if tx.frame.device == 0)
    assert len(starts) == 4 and len(h.drops) == 2  # queue limit 4
    assert starts[0] >= 0.005  # sensed busy until the neighbour's frame ended
    assert all(b - a >= float(airtime_s(100, 6.0)) for a, b in zip(starts, starts[1:], strict=False))


def test_vehicle_blockage_adds_nlosv_loss_only_to_blocked_links():
    # d1 stands between d0 and d2 (boxes 4.5 m x 1.8 m heading east); d3 is off to the side, unblocked
    cch = channel_cfg(178, vehicle_blockage=True)
    h = Harness([[0, 0], [40, 0], [80, 0], [0, 80]], cch=cch, length_m=4.5, seed=2)
    h.transmit_at(0.01, sender=0)
    h.kernel.run()
    tx = h.ended[0][0]
    by_rx = dict(zip((h.ids[d] for d in tx.candidates), tx.mean_rx_dbm, strict=True))
    free = {d: 20.0 - fspl_db(dist, 5.890e9) for d, dist in (("d1", 40.0), ("d2", 80.0), ("d3", 80.0))}
    assert by_rx["d1"] == pytest.approx(free["d1"]) and by_rx["d3"] == pytest.approx(free["d3"])
    # 3GPP TR 37.885 NLOSv: extra loss ~ N(9 + max(0, 15 log10(80) - 41), 4.5) dB = N(9, 4.5) at 80 m
    assert by_rx["d2"] != pytest.approx(free["d2"])
    assert -9 - 4 * 4.5 < by_rx["d2"] - free["d2"] < -9 + 4 * 4.5
