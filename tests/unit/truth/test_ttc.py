"""desim's time-to-collision conflicts (desim.truth.ttc) on hand-built kinematics; the comparison with
SUMO's SSM device on real runs is tests/integration/test_conflicts_vs_ssm.py."""

import types

import numpy as np
import pytest

from desim.truth.ttc import EXTRA_TIME_S, TtcConflicts, crossing_ttc_s, following_ttc_s
from desim.world import VehicleStates, World


def test_following_ttc_is_the_gap_over_the_closing_speed():
    ttc = following_ttc_s(np.array([20.0, 20.0, -0.5, 30.0]), np.array([20.0, 10.0, 15.0, 8.0]), 10.0)
    np.testing.assert_allclose(ttc, [2.0, np.inf, 0.0, np.inf])  # closing, equal speeds, overlap, opening


def _area(entry_m, exit_m, length_m, speed_mps):
    return tuple(np.atleast_1d(np.asarray(v, dtype=float)) for v in (entry_m, exit_m, length_m, speed_mps))


@pytest.mark.parametrize(
    ("ego", "foe", "expected_s"),
    [
        ((30.0, 33.0, 5.0, 10.0), (45.0, 48.0, 5.0, 15.0), 3.0),  # both reach the area at 3 s
        ((30.0, 33.0, 5.0, 10.0), (35.0, 38.0, 5.0, 10.0), 3.5),  # foe enters at 3.5 s, ego in it until 3.8
        ((30.0, 33.0, 5.0, 10.0), (60.0, 63.0, 5.0, 10.0), np.inf),  # ego has left (3.8 s) when foe enters
        ((-1.0, 2.0, 5.0, 0.0), (20.0, 23.0, 5.0, 10.0), 2.0),  # ego stands in the area: foe arrives at 2 s
        ((10.0, 13.0, 5.0, 0.0), (20.0, 23.0, 5.0, 10.0), np.inf),  # ego waits before the area
        ((-2.0, 1.0, 5.0, 5.0), (-1.0, 2.0, 5.0, 5.0), 0.0),  # both in it
    ],
)
def test_crossing_ttc_is_the_later_entry_when_the_occupancies_overlap(ego, foe, expected_s):
    assert crossing_ttc_s(_area(*ego), _area(*foe))[0] == pytest.approx(expected_s)
    assert crossing_ttc_s(_area(*foe), _area(*ego))[0] == pytest.approx(expected_s)  # symmetric


class Road:
    """A bridge on one straight 1 km lane without junctions."""

    lane_length_m = staticmethod(lambda lane: 1000.0)
    junction_foes = staticmethod(lambda vid, range_m: [])
    min_gap_m = staticmethod(lambda vid: 2.5)


def _step(world, t_s, front_x_m, speed_mps):
    """Follower f behind leader l (5 m long) on lane "a"; SUMO's gap excludes the follower's minGap."""
    gap = front_x_m[1] - 5.0 - front_x_m[0] - 2.5
    states = VehicleStates(
        t_s=t_s,
        ids=["f", "l"],
        front_xy_m=np.array([[front_x_m[0], 0.0], [front_x_m[1], 0.0]]),
        angle_deg=np.array([90.0, 90.0]),
        speed_mps=np.array(speed_mps, dtype=float),
        accel_mps2=np.zeros(2),
        lane_index=np.zeros(2, dtype=np.int16),
        lane_id=["a", "a"],
        lane_pos_m=np.array(front_x_m, dtype=float),
        leaders=(["l", ""], np.array([gap, -1.0])),
    )
    world.update(states)
    return types.SimpleNamespace(states=states)


def test_a_closing_episode_becomes_two_rows_once_it_has_been_over_for_the_extra_time():
    world, rows = World(), []
    table = types.SimpleNamespace(append=lambda **row: rows.append(row))
    conflicts = TtcConflicts(world=world, bridge=Road, table=table, threshold_s=3.0)
    name, dtype, default, hook = TtcConflicts.column(Road)
    world.add_static_column(name, dtype, default)
    for vid in ("f", "l"):
        world.depart(vid, length_m=5.0, **hook(vid))
    # 0.1-1.0 s: gap 20 m closing at 10 m/s (TTC 2 s), then at 5 m/s (TTC 4 s: no conflict)
    for k in range(1, 81):
        t = round(0.1 * k, 1)
        closing = 10.0 if t <= 1.0 else 5.0
        conflicts.on_step(_step(world, t, [100.0, 125.0], [10.0 + closing, 10.0]))
        if t <= 1.0 + EXTRA_TIME_S:
            assert not rows  # still open: seen below the threshold within the extra time
    assert len(rows) == 2 and not conflicts._open  # written during the run: only open conflicts are held
    conflicts.finish()
    assert [(r["ego"], r["foe"]) for r in rows] == [("f", "l"), ("l", "f")]
    assert (
        rows[0]["begin_s"] == 0.1 and rows[0]["end_s"] == 1.0 and rows[0]["min_ttc_s"] == pytest.approx(2.0)
    )
    assert rows[0]["x_m"] == pytest.approx(120.0)  # the follower's front moved by the 20 m gap
    assert conflicts.summary() == {"min_ttc_s": pytest.approx(2.0), "conflicts": 1}


def test_a_written_pair_is_forgotten_but_still_counted_once_a_vehicle_has_left():
    world = World()
    table = types.SimpleNamespace(append=lambda **row: None)
    conflicts = TtcConflicts(world=world, bridge=Road, table=table, threshold_s=3.0)
    name, dtype, default, hook = TtcConflicts.column(Road)
    world.add_static_column(name, dtype, default)
    for vid in ("f", "l"):
        world.depart(vid, length_m=5.0, **hook(vid))
    for k in range(1, 71):  # a conflict at 0.1 s, written at the 6 s sweep
        conflicts.on_step(_step(world, round(0.1 * k, 1), [100.0, 125.0], [20.0 if k == 1 else 10.0, 10.0]))
    assert conflicts._pairs == {("f", "l")}
    world.retire("l")
    alone = VehicleStates(
        t_s=8.0, ids=["f"], front_xy_m=np.array([[180.0, 0.0]]), angle_deg=np.array([90.0]),
        speed_mps=np.array([10.0]), accel_mps2=np.zeros(1), lane_index=np.zeros(1, dtype=np.int16),
        lane_id=["a"], lane_pos_m=np.array([180.0]), leaders=([""], np.array([-1.0])),
    )  # fmt: skip
    world.update(alone)
    conflicts.on_step(types.SimpleNamespace(states=alone))  # the 8 s sweep
    assert not conflicts._pairs and conflicts.summary()["conflicts"] == 1
