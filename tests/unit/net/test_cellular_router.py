import numpy as np
import pytest

from desim.config import CellularSection, ModelSpec
from desim.kernel import Kernel
from desim.net.cellular import TABLE5_MAX_S, CellularHops, hop_models
from desim.net.delivery import StaleFilter, filter_delivered
from desim.net.frames import CELLULAR_LOSS, DEAD_ZONE, DELIVERED, STALE, Message


def constant(latency_s):
    return ModelSpec(type="constant", latency_s=latency_s)


def cellular(**cfg):
    base = dict(
        uplink=constant(0.030),
        cloud=constant(0.005),
        downlink=constant(0.020),
        host=constant(0.0),
        cloud_to_cloud=constant(0.1),
        uplink_bps=1e6,
        downlink_bps=2e6,
    )
    return CellularHops(CellularSection(**{**base, **cfg}), Kernel(1).rng.stream("cell"))


def test_latency_is_the_sum_of_the_hops_plus_serialization():
    fates = cellular(two_clouds=True).draw(0.0, 500, 2, sender_in_hole=False)
    # 0.030 + 500*8/1e6 (4 ms) + 0.005 + 0.1 (cloud to cloud) + 0.020 + 500*8/2e6 (2 ms)
    expected = 0.030 + 0.004 + 0.005 + 0.100 + 0.020 + 0.002
    assert fates.arrival_s.tolist() == pytest.approx([expected, expected])
    assert list(fates.outcome) == [DELIVERED, DELIVERED]


def test_a_sender_in_a_coverage_hole_reaches_nobody():
    fates = cellular().draw(0.0, 1, 2, sender_in_hole=True)
    assert list(fates.outcome) == [DEAD_ZONE, DEAD_ZONE]


def test_loss_probability_applies_to_uplink_and_downlink():
    hops, n = cellular(loss_probability=0.2), 4000
    outcomes = [hops.draw(0.0, 1, 1, sender_in_hole=False).outcome[0] for _ in range(n)]
    delivered = sum(int(o == DELIVERED) for o in outcomes)
    p = 0.8 * 0.8  # both hops must survive
    assert abs(delivered / n - p) < 4 * np.sqrt(p * (1 - p) / n)
    assert all(o in (DELIVERED, CELLULAR_LOSS) for o in outcomes)


def test_thesis_table5_preset_maxima_over_5000_interactions():
    models = hop_models(CellularSection(preset="thesis_table5"))
    rng = np.random.default_rng(5)
    for hop, table5_hop in (
        ("uplink", "uplink"),
        ("cloud_to_cloud", "cloud_to_cloud"),
        ("downlink", "downlink"),
        ("host", "host"),
    ):
        worst = models[hop].sample_s(5000, rng).max()
        assert abs(worst - TABLE5_MAX_S[table5_hop]) <= 0.10 * TABLE5_MAX_S[table5_hop], hop


def test_stale_filter_keeps_newest_and_accepts_the_full_correction_of_a_low_copy():
    f = StaleFilter()
    rx = np.array([3, 4])
    assert f.accept("superframe", 1, rx, 10.0, "low").tolist() == [True, True]
    assert f.accept("superframe", 1, rx, 10.0, "full").tolist() == [True, True]  # correction (6.1.3)
    assert f.accept("superframe", 1, rx, 10.0, "full").tolist() == [False, False]  # duplicate
    assert f.accept("superframe", 1, np.array([3]), 9.0, "full").tolist() == [False]  # older: stale
    assert f.accept("bsm", 1, np.array([3]), 9.0, "full").tolist() == [True]  # classes are separate
    assert f.accept("superframe", 2, np.array([3]), 9.0, "full").tolist() == [True]  # senders are separate


def test_filter_delivered_marks_stale_and_decode_errors():
    f = StaleFilter()
    outcome = np.array([DELIVERED, DELIVERED], dtype=np.int8)
    first = Message(1, "bsm", "a", 1.0, b"ok")
    assert (
        filter_delivered(
            outcome, first, f, sender=0, receivers=np.array([1, 2]), decoder=lambda b: b
        ).tolist()
        == [DELIVERED] * 2
    )
    again = Message(1, "bsm", "a", 1.0, b"ok")  # the same generation by the other path
    assert (
        filter_delivered(
            outcome, again, f, sender=0, receivers=np.array([1, 2]), decoder=lambda b: b
        ).tolist()
        == [STALE] * 2
    )

    def broken(_b):
        raise ValueError("truncated")

    bad = Message(2, "bsm", "a", 2.0, b"\x00")
    from desim.net.frames import DECODE_ERROR

    assert (
        filter_delivered(outcome, bad, f, sender=0, receivers=np.array([1, 2]), decoder=broken).tolist()
        == [DECODE_ERROR] * 2
    )


def test_simulated_bsms_of_one_sender_are_filtered_per_vehicle_they_report():
    f = StaleFilter()
    outcome = np.array([DELIVERED, DELIVERED], dtype=np.int8)
    rx = np.array([1, 2])
    real = Message(1, "bsm", "av", 1.0, b"r")
    one = Message(2, "bsm", "av", 1.0, b"s", simulated_for="av/track3")
    other = Message(3, "bsm", "av", 1.0, b"s", simulated_for="av/track4")
    assert not real.simulated and one.simulated
    for message in (real, one, other):  # same sender, same instant: all three are new
        assert (
            filter_delivered(outcome, message, f, sender=0, receivers=rx, decoder=lambda b: b).tolist()
            == [DELIVERED] * 2
        )
    again = Message(2, "bsm", "av", 1.0, b"s", simulated_for="av/track3")  # the copy by the other path
    assert (
        filter_delivered(outcome, again, f, sender=0, receivers=rx, decoder=lambda b: b).tolist()
        == [STALE] * 2
    )
    later = Message(4, "bsm", "av", 1.1, b"s", simulated_for="av/track3")
    assert filter_delivered(
        outcome[:1], later, f, sender=0, receivers=rx[:1], decoder=lambda b: b
    ).tolist() == [DELIVERED]
