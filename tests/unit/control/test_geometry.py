"""Perceived objects in each AV's frame: corridors, nearest object per AV, junction conflicts."""

import numpy as np
import pytest

from desim.control import approaching_conflict, nearest_per_owner, to_vehicle_frame

AREA = dict(search_radius_m=120.0, window_s=6.5, min_speed_mps=0.5)


def test_objects_in_the_vehicle_frame():
    own_xy = np.array([[0.0, 0.0], [100.0, 0.0]])
    heading = np.array([np.pi / 2, 0.0])  # the first AV faces north, the second east
    owner = np.array([0, 0, 1])
    xy = np.array([[0.0, 10.0], [-3.2, 0.0], [90.0, 1.0]])
    vel = np.array([[0.0, 5.0], [1.0, 0.0], [-2.0, 0.0]])
    dx, dy, v_along = to_vehicle_frame(owner, xy, vel, own_xy, heading)
    assert dx == pytest.approx([10.0, 0.0, -10.0])
    assert dy == pytest.approx([0.0, 3.2, 1.0])  # west of a north-facing AV is its left
    assert v_along == pytest.approx([5.0, 0.0, -2.0])


def test_nearest_per_owner_picks_the_smallest_key_among_the_mask():
    owner = np.array([0, 0, 1, 1, 2])
    key = np.array([5.0, 3.0, 1.0, 2.0, 0.5])
    mask = np.array([True, True, False, True, False])
    assert nearest_per_owner(owner, key, mask, 4).tolist() == [1, 3, -1, -1]
    assert nearest_per_owner(owner[:0], key[:0], mask[:0], 2).tolist() == [-1, -1]
    # one sort for several masks: a row of answers per mask
    masks = np.array([mask, ~mask])
    assert nearest_per_owner(owner, key, masks, 4).tolist() == [[1, 3, -1, -1], [-1, 2, 4, -1]]
    assert nearest_per_owner(owner[:0], key[:0], masks[:, :0], 2).tolist() == [[-1, -1], [-1, -1]]


def test_junction_conflict_inside_or_arriving_within_the_window():
    centre = np.zeros((5, 2))
    xy = np.array([[5.0, 0.0], [60.0, 0.0], [60.0, 0.0], [-30.0, 0.0], [0.0, 200.0]])
    vel = np.array([[0.0, 0.0], [-10.0, 0.0], [-5.0, 0.0], [-10.0, 0.0], [0.0, -50.0]])
    # inside (r 5 <= 8); 52 m to go at 10 m/s = 5.2 s <= 6.5; at 5 m/s 10.4 s > 6.5; moving away; beyond 120 m
    got = approaching_conflict(xy, vel, centre, 8.0, **AREA)
    assert got.tolist() == [True, True, False, False, False]
    standing = approaching_conflict(np.array([[20.0, 0.0]]), np.array([[-0.2, 0.0]]), centre[:1], 8.0, **AREA)
    assert not standing[0]  # waiting at its own stop line
