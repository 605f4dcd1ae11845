import math

import numpy as np
import pytest

import radio_models
from radio_models.shadowing import count_blockers


def _links(n, seed=0, size=500.0):
    g = np.random.default_rng(seed)
    return g.uniform(0, size, (n, 2)), g.uniform(0, size, (n, 2))


def test_no_shadowing_and_iid_lognormal():
    tx, rx = _links(20_000)
    assert np.all(radio_models.create("no_shadowing").sample_db(tx, rx, np.random.default_rng(0)) == 0)
    x = radio_models.create("lognormal", sigma_db=4.0).sample_db(tx, rx, np.random.default_rng(0))
    assert x.shape == (20_000,)
    assert abs(x.mean()) < 4 * 4.0 / math.sqrt(len(x))
    assert x.std() == pytest.approx(4.0, rel=0.03)


def test_correlated_shadowing_is_a_fixed_symmetric_field_of_std_sigma():
    model = radio_models.create("correlated_lognormal", sigma_db=3.0, decorrelation_m=20.0, field_seed=4)
    tx, rx = _links(5000, size=5000.0)
    a = model.sample_db(tx, rx, np.random.default_rng(0))
    np.testing.assert_array_equal(a, model.sample_db(tx, rx, np.random.default_rng(99)))  # rng unused
    np.testing.assert_allclose(a, model.sample_db(rx, tx, None))  # reciprocal
    assert a.std() == pytest.approx(3.0, rel=0.1)
    other = radio_models.create("correlated_lognormal", field_seed=5).sample_db(tx, rx, None)
    assert not np.allclose(a, other)


def test_correlated_shadowing_has_exponential_autocorrelation():
    # a zero-length link at p takes sigma * g(p); over many fields corr(g(p), g(p + r)) = exp(-r / 20)
    p, lags = np.array([[123.0, -45.0]]), np.array([0.0, 5.0, 20.0, 60.0])
    points = p + np.stack([lags, np.zeros_like(lags)], axis=1)
    values = np.array(
        [
            radio_models.create("correlated_lognormal", sigma_db=1.0, field_seed=s).sample_db(
                points, points, None
            )
            for s in range(400)
        ]
    )
    measured = [np.corrcoef(values[:, 0], values[:, i])[0, 1] for i in range(len(lags))]
    np.testing.assert_allclose(measured, np.exp(-lags / 20.0), atol=0.15)


def test_nearby_links_get_nearly_the_same_value():
    model = radio_models.create("correlated_lognormal")
    tx, rx = np.array([[0.0, 0.0], [0.5, 0.3]]), np.array([[200.0, 10.0], [200.4, 9.8]])
    values = model.sample_db(tx, rx, None)
    assert abs(values[0] - values[1]) < 0.5


def test_vehicle_blockage_mean_and_sigma_follow_tr_37885():
    model = radio_models.create("vehicle_blockage")
    n = 20_000
    for d, mean in [(100.0, 9.0), (1000.0, 9.0 + 15 * 3 - 41)]:  # max(0, 30 - 41) = 0; 45 - 41 = 4 -> 13 dB
        tx, rx = np.zeros((n, 2)), np.tile([d, 0.0], (n, 1))
        x = model.sample_db(tx, rx, np.random.default_rng(1), blocker_count=np.ones(n, dtype=int))
        assert abs(x.mean() - mean) < 4 * 4.5 / math.sqrt(n)
        assert x.std() == pytest.approx(4.5, rel=0.03)
    counts = np.array([0, 2, 0, 1])
    x = model.sample_db(
        np.zeros((4, 2)), np.full((4, 2), 50.0), np.random.default_rng(2), blocker_count=counts
    )
    assert np.all(x[counts == 0] == 0) and np.all(x[counts > 0] != 0)


def test_count_blockers_on_a_hand_scene():
    centers = np.array([[50.0, 0.0], [0.0, 0.0], [100.0, 0.0], [50.0, 3.0]])
    headings = np.array([0.0, 0.0, 0.0, np.pi / 2])  # the last box stands across the road: 4.5 m along y
    tx = np.array([[0.0, 0.0], [0.0, 6.0], [0.0, 0.0]])
    rx = np.array([[100.0, 0.0], [100.0, 6.0], [100.0, 0.0]])
    counts = count_blockers(
        tx, rx, centers, headings, 4.5, 1.8, exclude_tx=[1, -1, 1], exclude_rx=[2, -1, -1]
    )
    # box 3 covers x in [49.1, 50.9], y in [0.75, 5.25]: the links at y = 0 and y = 6 miss it.
    # link 0 (own boxes 1 and 2 excluded) crosses box 0; link 1 misses all; link 2 keeps box 2 -> boxes 0, 2
    np.testing.assert_array_equal(counts, [1, 0, 2])


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _segments_intersect(p1, p2, q1, q2):
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    return (d1 > 0) != (d2 > 0) and (d3 > 0) != (d4 > 0)


def _inside(point, corners):
    signs = [_cross(corners[i], corners[(i + 1) % 4], point) for i in range(4)]
    return all(s >= 0 for s in signs) or all(s <= 0 for s in signs)


def _brute_force(tx, rx, centers, headings, lengths, widths, *, exclude_tx, exclude_rx):
    counts = []
    for i in range(len(tx)):
        hits = 0
        for j in range(len(centers)):
            if j in (exclude_tx[i], exclude_rx[i]):
                continue
            c, s = math.cos(headings[j]), math.sin(headings[j])
            u, v = (c * lengths[j] / 2, s * lengths[j] / 2), (-s * widths[j] / 2, c * widths[j] / 2)
            x, y = centers[j]
            corners = [
                (x + a * u[0] + b * v[0], y + a * u[1] + b * v[1])
                for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))
            ]
            edge_hit = any(
                _segments_intersect(tx[i], rx[i], corners[k], corners[(k + 1) % 4]) for k in range(4)
            )
            hits += edge_hit or _inside(tx[i], corners) or _inside(rx[i], corners)
        counts.append(hits)
    return np.array(counts)


@pytest.mark.parametrize("seed", range(5))
def test_count_blockers_matches_a_brute_force_reference_on_random_scenes(seed):
    g = np.random.default_rng(seed)
    n, m = 60, 40
    centers = g.uniform(0, 200, (m, 2))
    headings = g.uniform(-np.pi, np.pi, m)
    lengths, widths = g.uniform(3, 12, m), g.uniform(1.6, 2.6, m)
    own_tx, own_rx = g.integers(0, m, n), g.integers(-1, m, n)
    tx = centers[own_tx] + g.normal(0, 0.5, (n, 2))
    rx = np.where((own_rx >= 0)[:, None], centers[np.maximum(own_rx, 0)], g.uniform(0, 200, (n, 2)))
    tx[:5] = rx[:5] + [1e-3, 0]  # very short links, some inside boxes
    tx[5], rx[5] = [50.0, 20.0], [50.0, 180.0]  # vertical and horizontal segments
    tx[6], rx[6] = [10.0, 100.0], [190.0, 100.0]
    scene = (tx, rx, centers, headings, lengths, widths)
    fast = count_blockers(*scene, exclude_tx=own_tx, exclude_rx=own_rx)
    slow = _brute_force(*scene, exclude_tx=own_tx, exclude_rx=own_rx)
    np.testing.assert_array_equal(fast, slow)
    assert fast.sum() > 0


def test_count_blockers_without_exclusions_counts_the_own_boxes():
    centers = np.array([[0.0, 0.0], [20.0, 0.0]])
    counts = count_blockers([[0.0, 0.0]], [[20.0, 0.0]], centers, [0.0, 0.0], 4.5, 1.8)
    np.testing.assert_array_equal(counts, [2])
