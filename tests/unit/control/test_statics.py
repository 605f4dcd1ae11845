"""The per-AV arrays control rebuilds when its AVs or their lanes change."""

import numpy as np
import pytest

from desim.config import ControlSection
from desim.control.state import AvState, TypeParams
from desim.control.statics import BY_SIDE, LEFT, RIGHT, build_statics

PASSENGER = TypeParams(
    accel_mps2=2.6,
    decel_mps2=4.5,
    tau_s=1.0,
    min_gap_m=2.5,
    max_speed_mps=55.0,
    speed_factor=1.1,
    emergency_decel_mps2=9.0,
)


def lane(lanes=3, max_speed_mps=33.0):
    return {
        "width_m": 3.2,
        "length_m": 500.0,
        "max_speed_mps": max_speed_mps,
        "lanes": lanes,
        "stop": False,
        "junction_xy_m": (np.nan, np.nan),
        "junction_radius_m": 0.0,
    }


def statics(cfg, states, lane_ids, lanes, lane_index):
    length_m = np.full(len(states), 5.0)
    return build_statics(cfg, states, lane_ids, lanes, length_m=length_m, lane_index=np.array(lane_index))


def test_idm_from_the_vehicle_type_or_the_configured_overrides():
    states = [AvState(PASSENGER, 0.0, False), AvState(PASSENGER, 0.0, False)]
    s = statics(ControlSection(), states, ["hw1_0", "hw2_1"], [lane(), lane(max_speed_mps=20.0)], [0, 1])
    assert s.idm.v0_mps == pytest.approx([33.0 * 1.1, 20.0 * 1.1])  # speedFactor x lane limit < maxSpeed
    assert s.idm.a_mps2.tolist() == [2.6, 2.6] and s.idm.s0_m.tolist() == [2.5, 2.5]
    assert s.min_accel_mps2.tolist() == [-9.0, -9.0] and s.half_length_m.tolist() == [2.5, 2.5]
    strict = ControlSection(accel_mps2=1.5, min_gap_m=4.0)
    s = statics(strict, states, ["hw1_0", "hw2_1"], [lane(), lane()], [0, 1])
    assert s.idm.a_mps2.tolist() == [1.5, 1.5] and s.idm.s0_m.tolist() == [4.0, 4.0]
    assert s.idm.b_mps2.tolist() == [4.5, 4.5]


def test_route_columns_sides_and_the_end_of_a_lane_to_leave():
    st = AvState(PASSENGER, 0.0, False)
    st.best_lanes = {0: (0, 900.0), 1: (-1, 250.0)}  # lane 1 must be left to the right within 250 m
    s = statics(ControlSection(), [st], ["hw1_1"], [lane(lanes=2)], [1])
    assert s.need_sign.tolist() == [-1] and s.lane_end_m.tolist() == [250.0]
    assert s.no_change_needed.tolist() == [[True, False, True]]  # lane 2 does not exist: nothing needed
    assert s.drivable_m[0, [RIGHT, LEFT]].tolist() == [900.0, np.inf]
    assert s.drivable_m[:, BY_SIDE].tolist() == [[np.inf, 900.0]]  # left, right
    assert s.side_lane_index[:, 0].tolist() == [2, 0] and s.side_exists[:, 0].tolist() == [False, True]
    assert s.on_edge.tolist() == [True]
    inside = statics(ControlSection(), [AvState(PASSENGER, 0.0, False)], [":j0_0_0"], [lane()], [0])
    assert inside.on_edge.tolist() == [False] and inside.lane_end_m.tolist() == [np.inf]
