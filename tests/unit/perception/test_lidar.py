"""LIDAR scan against an independent brute-force reference (rays against the 4 edges in world frame)."""

import numpy as np
import pytest

from desim.perception.lidar import scan


def corners_xy(centers_xy, headings_rad, lengths_m, widths_m):
    """(m, 4, 2) corners in order around each rectangle."""
    sx = np.array([1, -1, -1, 1])[None, :] * (lengths_m[:, None] / 2)
    sy = np.array([1, 1, -1, -1])[None, :] * (widths_m[:, None] / 2)
    c, s = np.cos(headings_rad)[:, None], np.sin(headings_rad)[:, None]
    return np.stack((centers_xy[:, :1] + c * sx - s * sy, centers_xy[:, 1:] + s * sx + c * sy), axis=-1)


def brute_force(
    origins_xy, headings_rad, centers_xy, box_h_rad, lengths_m, widths_m, beams, max_range_m, self_index
):
    """Nearest crossing t >= 0 of each beam with any rectangle edge: segment-ray intersection."""
    p = corners_xy(centers_xy, box_h_rad, lengths_m, widths_m)
    e = np.roll(p, -1, axis=1) - p
    ranges = np.full((len(origins_xy), beams), np.inf)
    index = np.full((len(origins_xy), beams), -1)
    for i, (o, h) in enumerate(zip(origins_xy, headings_rad, strict=True)):
        a = h + np.arange(beams) * 2 * np.pi / beams
        dx, dy = np.cos(a)[:, None, None], np.sin(a)[:, None, None]
        wx, wy = p[None, :, :, 0] - o[0], p[None, :, :, 1] - o[1]
        denom = dx * e[None, :, :, 1] - dy * e[None, :, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * e[None, :, :, 1] - wy * e[None, :, :, 0]) / denom
            u = (wx * dy - wy * dx) / denom
        ok = (denom != 0) & (t >= 0) & (u >= 0) & (u <= 1) & (t <= max_range_m)
        if self_index is not None and self_index[i] >= 0:
            ok[:, self_index[i], :] = False
        per_box = np.where(ok, t, np.inf).min(axis=2)
        ranges[i] = per_box.min(axis=1)
        index[i] = np.where(np.isfinite(ranges[i]), per_box.argmin(axis=1), -1)
    return ranges, index


def random_scene(seed, n_boxes=40, n_sensors=5):
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-50, 50, (n_boxes, 2))
    headings = rng.uniform(-np.pi, np.pi, n_boxes)
    lengths, widths = rng.uniform(3, 12, n_boxes), rng.uniform(1.5, 2.6, n_boxes)
    own = rng.choice(n_boxes, 3, replace=False)
    origins = np.vstack((centers[own] + rng.normal(0, 0.3, (3, 2)), rng.uniform(-20, 20, (n_sensors - 3, 2))))
    self_index = np.r_[own, -np.ones(n_sensors - 3, dtype=int)]
    return origins, rng.uniform(-np.pi, np.pi, n_sensors), centers, headings, lengths, widths, self_index


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("beams, max_range_m", [(720, 120.0), (360, 45.0), (1001, 70.0)])
def test_matches_brute_force_on_random_scenes(seed, beams, max_range_m):
    origins, headings, centers, box_h, lengths, widths, own = random_scene(seed)
    got, got_index = scan(
        origins,
        headings,
        centers,
        box_h,
        lengths,
        widths,
        beams=beams,
        max_range_m=max_range_m,
        self_index=own,
        return_index=True,
    )
    want, want_index = brute_force(
        origins, headings, centers, box_h, lengths, widths, beams, max_range_m, own
    )
    assert np.isfinite(want).sum() > 0.3 * want.size  # occlusion and many boxes are exercised
    np.testing.assert_array_equal(np.isfinite(got), np.isfinite(want))
    np.testing.assert_allclose(got[np.isfinite(want)], want[np.isfinite(want)], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(got_index, want_index)


def test_without_self_exclusion_a_sensor_sees_its_own_box_from_inside():
    origins, headings, centers, box_h, lengths, widths, _ = random_scene(7)
    got = scan(origins, headings, centers, box_h, lengths, widths)
    want, _ = brute_force(origins, headings, centers, box_h, lengths, widths, 720, 120.0, None)
    assert np.isfinite(got[:3]).all()
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


@pytest.mark.parametrize("heading_rad", [0.0, 1.0, -2.5, np.pi])
def test_box_straight_ahead_at_10_m(heading_rad):
    direction = np.array([np.cos(heading_rad), np.sin(heading_rad)])
    origin = np.array([[3.0, -4.0]])
    ranges = scan(origin, [heading_rad], origin + 12.25 * direction, [heading_rad], [4.5], [1.8])
    assert ranges[0, 0] == pytest.approx(10.0, abs=1e-12)
    assert np.isfinite(ranges[0, [1, -1]]).all()  # the box straddles beam 0
    assert np.isinf(ranges[0, 360])  # behind the sensor
    assert (
        np.isfinite(ranges).sum() == 21
    )  # half-width 0.9 m at 10 m: atan(0.09) / 0.5 deg = 10.3 beams a side


def test_occlusion_nearest_box_wins():
    ranges, index = scan(
        [[0, 0]], [0.0], [[12.25, 0], [30.0, 0]], [0.0, 0.0], [4.5, 4.5], [1.8, 8.0], return_index=True
    )
    assert ranges[0, 0] == pytest.approx(10.0) and index[0, 0] == 0
    hidden = np.flatnonzero(index[0] == 1)  # only the far box's outer parts show past the near one
    assert len(hidden) > 0 and np.all(np.abs(np.where(hidden > 360, hidden - 720, hidden)) > 10)


def test_self_exclusion():
    centers = np.array([[0.0, 0.0], [20.0, 0.0]])
    args = (centers, [0.0, 0.0], [4.5, 4.5], [1.8, 1.8])
    excluded = scan(centers[:1], [0.0], *args, self_index=[0])
    included = scan(centers[:1], [0.0], *args)
    assert np.isfinite(excluded).sum() == 11 and excluded[0, 0] == pytest.approx(17.75)
    assert np.isfinite(included).all() and included[0, 0] == pytest.approx(2.25)


def test_box_beyond_range_is_not_seen():
    assert np.isinf(scan([[0, 0]], [0.0], [[122.3, 0]], [0.0], [4.5], [1.8])).all()  # near face at 120.05 m
    assert scan([[0, 0]], [0.0], [[121.2, 0]], [0.0], [4.5], [1.8])[0, 0] == pytest.approx(118.95)
    assert np.isinf(scan([[0, 0]], [0.0], [[80.0, 0]], [0.0], [4.5], [1.8], max_range_m=50.0)).all()


@pytest.mark.parametrize("box_heading_rad", [0.0, np.pi / 2, 0.7])
def test_box_straddling_the_pi_wraparound(box_heading_rad):
    centers = np.array([[-10.0, 0.0]])  # behind a sensor heading east: bearings around +-pi
    ranges = scan([[0, 0]], [0.0], centers, [box_heading_rad], [4.5], [1.8])
    want, _ = brute_force(
        np.zeros((1, 2)),
        [0.0],
        centers,
        np.array([box_heading_rad]),
        np.array([4.5]),
        np.array([1.8]),
        720,
        120.0,
        None,
    )
    assert np.isfinite(ranges[0, [359, 360, 361]]).all()
    np.testing.assert_allclose(ranges, want, rtol=0, atol=1e-9)


def test_empty_inputs():
    assert scan(np.zeros((0, 2)), [], [[5, 5]], [0], [4], [2]).shape == (0, 720)
    ranges, index = scan([[0, 0]], [0.0], np.zeros((0, 2)), [], [], [], beams=8, return_index=True)
    assert np.isinf(ranges).all() and (index == -1).all() and ranges.shape == (1, 8)
