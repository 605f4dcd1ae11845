"""desim.geometry: Motion (positions of some rows are those of all rows, whatever stops) and box distances."""

import numpy as np

from desim.geometry import Motion, box_distance_m, box_distance_pairs_m


def test_positions_of_some_rows_equal_those_of_all_rows():
    rng = np.random.default_rng(3)
    n = 40
    z0 = rng.uniform(-500, 500, n) + 1j * rng.uniform(-500, 500, n)
    speed, accel, heading = rng.uniform(0, 35, n), rng.uniform(-8, 3, n), rng.uniform(-np.pi, np.pi, n)
    motion = Motion(10.0, z0, speed, accel, heading)
    rows = np.array([3, 17, 0, 39])
    for t_s in (9.0, 10.0, 10.05, 10.1, 14.0):  # before t0, at it, before and after some vehicles stop
        np.testing.assert_array_equal(motion.at_rows(t_s, rows), motion.at(t_s)[rows])
        assert motion.at_rows(t_s, 17) == motion.at(t_s)[17]
    stopped = speed / np.maximum(-accel, 1e-9) < 4.0
    late, later = motion.at(14.0), motion.at(20.0)
    np.testing.assert_allclose(late[stopped & (accel < 0)], later[stopped & (accel < 0)])  # they stay stopped


def _broadcast_box_distance(points, centres, heading, length, width):
    """The distance by whole broadcast arrays (the reference formulation)."""
    d = points - centres
    c, s = np.cos(heading), np.sin(heading)
    along = np.abs(d[..., 0] * c + d[..., 1] * s) - length / 2
    across = np.abs(-d[..., 0] * s + d[..., 1] * c) - width / 2
    return np.hypot(np.maximum(along, 0.0), np.maximum(across, 0.0))


def test_box_distances_are_those_of_broadcast_arrays():
    """Points around, on and inside boxes of any heading, NaN and infinite ones: the compiled distances are
    the broadcast formulation's, bit for bit, all pairs and pair by pair."""
    rng = np.random.default_rng(3)
    centres = rng.uniform(-50, 50, (40, 2))
    heading = rng.uniform(-np.pi, np.pi, 40)
    length, width = rng.uniform(3.0, 12.0, 40), rng.uniform(1.5, 2.6, 40)
    points = np.concatenate((rng.uniform(-60, 60, (70, 2)), centres[:10] + rng.normal(0, 1.0, (10, 2))))
    points[3], points[7, 0], heading[5], length[6] = np.nan, np.inf, np.nan, np.nan
    got = box_distance_m(points, centres, heading, length, width)
    expected = _broadcast_box_distance(points[:, None], centres[None], heading, length, width)
    assert np.array_equal(got, expected, equal_nan=True)
    assert (got == 0).sum() >= 5 and np.isnan(got).any()  # points inside boxes, and NaN ones
    pairs = box_distance_pairs_m(points[:40], centres, heading, length, width)
    assert np.array_equal(pairs, expected[np.arange(40), np.arange(40)], equal_nan=True)
    one = box_distance_pairs_m(points, centres[:1], heading[:1], length[:1], width[:1])  # one box, broadcast
    assert np.array_equal(one, expected[:, 0], equal_nan=True)


def test_positions_at_each_instant_are_those_at_its_own_instant():
    """Rows at their own instants (before t0, while moving, after some stop): the values at_rows gives for
    each instant alone, bit for bit, with and without accelerations."""
    rng = np.random.default_rng(4)
    n = 50
    z0 = rng.uniform(-500, 500, n) + 1j * rng.uniform(-500, 500, n)
    speed, heading = rng.uniform(0, 35, n), rng.uniform(-np.pi, np.pi, n)
    for accel in (rng.uniform(-8, 3, n), np.zeros(n)):
        motion = Motion(10.0, z0, speed, accel, heading)
        rows = rng.integers(0, n, 300)
        t_s = rng.choice([9.0, 10.0, 10.03, 10.1, 13.0, 20.0], 300)
        expected = np.array(
            [motion.at_rows(float(t), np.array([r]))[0] for t, r in zip(t_s, rows, strict=True)]
        )
        assert np.array_equal(motion.at_each(t_s, rows), expected)
