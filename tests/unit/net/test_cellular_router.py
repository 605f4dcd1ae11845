import numpy as np
import pytest

from desim.config import CellularSection, ModelSpec
from desim.kernel import Kernel
from desim.net.cellular import TABLE5_MAX_S, Cellular, hop_models
from desim.net.frames import CELLULAR_LOSS, DEAD_ZONE, DELIVERED, STALE, Message
from desim.net.router import StaleFilter, filter_delivered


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
    k = Kernel(1)
    results, arrivals = [], []
    net = Cellular(
        k,
        CellularSection(**{**base, **cfg}),
        k.rng.stream("cell"),
        lambda m, ids, outcome, arrival_s, hops: results.append((ids, outcome, arrival_s)),
    )
    return k, net, results, arrivals


def test_latency_is_the_sum_of_the_hops_plus_serialization():
    k, net, results, arrivals = cellular(two_clouds=True)
    msg = Message(1, "superframe", "a", 0.0, b"x" * 500)
    net.send(msg, 500, False, ["b", "c"], lambda m, r, t, hops: arrivals.append((r, t, hops)))
    k.run()
    # 0.030 + 500*8/1e6 (4 ms) + 0.005 + 0.1 (cloud to cloud) + 0.020 + 500*8/2e6 (2 ms)
    expected = 0.030 + 0.004 + 0.005 + 0.100 + 0.020 + 0.002
    assert [(r, pytest.approx(t)) for r, t, _ in arrivals] == [("b", expected), ("c", expected)]
    assert list(results[0][1]) == [DELIVERED, DELIVERED]


def test_a_sender_in_a_coverage_hole_reaches_nobody():
    k, net, results, arrivals = cellular()
    net.send(Message(1, "bsm", "a", 0.0, b"x"), 1, True, ["b", "c"], lambda *a: arrivals.append(a))
    k.run()
    assert arrivals == [] and list(results[0][1]) == [DEAD_ZONE, DEAD_ZONE]


def test_loss_probability_applies_to_uplink_and_downlink():
    k, net, results, arrivals = cellular(loss_probability=0.2)
    n = 4000
    for i in range(n):
        net.send(Message(i, "bsm", "a", 0.0, b"x"), 1, False, ["b"], lambda *a: None)
    k.run()
    delivered = sum(int(r[1][0] == DELIVERED) for r in results)
    p = 0.8 * 0.8  # both hops must survive
    assert abs(delivered / n - p) < 4 * np.sqrt(p * (1 - p) / n)
    assert all(r[1][0] in (DELIVERED, CELLULAR_LOSS) for r in results)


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
    assert filter_delivered(outcome, first, lambda b: b, f, 0, np.array([1, 2])).tolist() == [DELIVERED] * 2
    again = Message(1, "bsm", "a", 1.0, b"ok")  # the same generation by the other path
    assert filter_delivered(outcome, again, lambda b: b, f, 0, np.array([1, 2])).tolist() == [STALE] * 2

    def broken(_b):
        raise ValueError("truncated")

    bad = Message(2, "bsm", "a", 2.0, b"\x00")
    from desim.net.frames import DECODE_ERROR

    assert filter_delivered(outcome, bad, broken, f, 0, np.array([1, 2])).tolist() == [DECODE_ERROR] * 2


def test_simulated_bsms_of_one_sender_are_filtered_per_vehicle_they_report():
    f = StaleFilter()
    outcome = np.array([DELIVERED, DELIVERED], dtype=np.int8)
    rx = np.array([1, 2])
    real = Message(1, "bsm", "av", 1.0, b"r")
    one = Message(2, "bsm", "av", 1.0, b"s", simulated_for="av/track3")
    other = Message(3, "bsm", "av", 1.0, b"s", simulated_for="av/track4")
    assert not real.simulated and one.simulated
    for message in (real, one, other):  # same sender, same instant: all three are new
        assert filter_delivered(outcome, message, lambda b: b, f, 0, rx).tolist() == [DELIVERED] * 2
    again = Message(2, "bsm", "av", 1.0, b"s", simulated_for="av/track3")  # the copy by the other path
    assert filter_delivered(outcome, again, lambda b: b, f, 0, rx).tolist() == [STALE] * 2
    later = Message(4, "bsm", "av", 1.1, b"s", simulated_for="av/track3")
    assert filter_delivered(outcome[:1], later, lambda b: b, f, 0, rx[:1]).tolist() == [DELIVERED]
