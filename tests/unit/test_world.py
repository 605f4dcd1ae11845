import numpy as np
import pytest

from desim.geometry import heading_from_sumo_angle
from desim.roles import Role
from desim.world import VehicleStates, World


def states(t_s, ids, front_xy, angle_deg, speed, accel):
    n = len(ids)
    return VehicleStates(
        t_s,
        list(ids),
        np.array(front_xy, float).reshape(n, 2),
        np.array(angle_deg, float),
        np.array(speed, float),
        np.array(accel, float),
        np.zeros(n, np.int16),
        ["e_0"] * n,
        np.zeros(n),
    )


def test_sumo_angle_to_heading():
    # SUMO: 0 deg = north, 90 deg = east, clockwise. desim: radians counter-clockwise from east.
    got = heading_from_sumo_angle(np.array([0.0, 90.0, 180.0, 270.0, 45.0]))
    np.testing.assert_allclose(got, [np.pi / 2, 0.0, -np.pi / 2, np.pi, np.pi / 4], atol=1e-12)


def test_centre_is_half_a_length_behind_the_front_bumper():
    w = World()
    w.depart("a", length_m=4.0, width_m=2.0)
    w.depart("b", length_m=10.0, width_m=2.5)
    w.update(states(0.1, ["a", "b"], [[10, 0], [0, 20]], [90.0, 0.0], [5, 5], [0, 0]))
    np.testing.assert_allclose(w.x_m, [8.0, 0.0], atol=1e-12)  # heading east: centre 2 m west
    np.testing.assert_allclose(w.y_m, [0.0, 15.0], atol=1e-12)  # heading north: centre 5 m south


def test_static_columns_follow_rows_when_vehicles_come_and_go():
    w = World()
    w.add_static_column("phase.bsm", np.float64, 0.0)
    for vid, length in (("a", 4.0), ("b", 5.0), ("c", 6.0)):
        w.depart(
            vid, length_m=length, role=int(Role.AV if vid == "b" else Role.LEGACY), **{"phase.bsm": 0.01}
        )
    w.update(states(0.1, ["a", "b", "c"], np.zeros((3, 2)), [90] * 3, [1] * 3, [0] * 3))
    w.retire("a")
    w.update(states(0.2, ["b", "c"], np.zeros((2, 2)), [90] * 2, [1] * 2, [0] * 2))
    assert w.ids == ["b", "c"] and w.index == {"b": 0, "c": 1}
    np.testing.assert_array_equal(w.length_m, [5.0, 6.0])
    np.testing.assert_array_equal(w.rows_with_role(Role.AV), [True, False])
    np.testing.assert_array_equal(w.column("phase.bsm"), [0.01, 0.01])


def test_unknown_static_column_is_refused():
    with pytest.raises(KeyError):
        World().depart("a", colour="red")


def test_extrapolation_at_constant_acceleration_and_stop():
    w = World()
    w.depart("go", length_m=0.0)
    w.depart("brake", length_m=0.0)
    # "go": 10 m/s east, +2 m/s^2; "brake": 4 m/s north, -2 m/s^2 -> stops after 2 s, 4 m.
    w.update(states(1.0, ["go", "brake"], [[0, 0], [0, 0]], [90.0, 0.0], [10, 4], [2, -2]))
    p = w.position_at(1.5)
    np.testing.assert_allclose(p[0], [10 * 0.5 + 0.5 * 2 * 0.25, 0.0], atol=1e-9)  # 5.25 m
    np.testing.assert_allclose(p[1], [0.0, 4 * 0.5 - 0.5 * 2 * 0.25], atol=1e-9)  # 1.75 m
    p_late = w.position_at(4.0, rows=np.array([1]))
    np.testing.assert_allclose(p_late[0], [0.0, 4.0], atol=1e-9)  # v^2 / 2|a| = 16 / 4
