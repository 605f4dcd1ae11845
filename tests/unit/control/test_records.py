"""The control table's rows and the summary's counts, FN reactions among them."""

import numpy as np

from desim.control.records import CONTROL_SCHEMA, Reaction, ReactionLog
from desim.control.state import Step
from desim.recorder import Recorder


def step_of(*ids):
    k = len(ids)
    return Step(
        now_s=12.5,
        rows=np.arange(k),
        ids=ids,
        states=(),
        lane_ids=tuple(f"hw1_{i}" for i in range(k)),
        lane_pos_m=np.zeros(k),
        v_mps=np.full(k, 20.0),
        xy_m=np.zeros((k, 2)),
        heading_rad=np.zeros(k),
    )


def reaction(i, action, from_fusion, **more):
    given = dict(target_lane=0, gap_m=30.0, other_speed_mps=15.0) | more
    return Reaction(av_index=i, action=action, from_fusion=from_fusion, **given)


def test_only_what_fusion_alone_caused_is_an_fn_reaction():
    log = ReactionLog(Recorder().table("control", CONTROL_SCHEMA))
    step = step_of("av0", "av1")
    log.add(
        step,
        np.array([-1.5, 0.5]),
        [
            reaction(0, "follow", True),  # a fused leader followed, no harder braking: not an FN reaction
            reaction(1, "slow_fn", True),
            reaction(0, "yield", False),
            reaction(1, "yield", True),
            reaction(0, "lane_change_abort", True, gap_rear_m=8.0),
            reaction(1, "lane_change", False, target_lane=2, gap_rear_m=20.0),
        ],
    )
    summary = log.summary(avs_taken_over=2)
    assert summary["control_fn_reactions"] == 3 and summary["control_avs"] == 2
    assert summary["control_follows"] == summary["control_slow_fn"] == summary["control_lane_changes"] == 1
    assert summary["control_yields"] == 2 and summary["control_lane_change_waits"] == 0


def test_a_row_carries_the_avs_state_and_what_it_reacted_to():
    table = Recorder().table("control", CONTROL_SCHEMA)
    ReactionLog(table).add(step_of("av0", "av1"), np.array([-1.5, 0.5]), [reaction(1, "follow", False)])
    (row,) = table.to_arrow().to_pylist()
    assert row == {
        "t_s": 12.5,
        "av": "av1",
        "action": "follow",
        "lane": "hw1_1",
        "target_lane": 0,
        "speed_mps": 20.0,
        "accel_mps2": 0.5,
        "gap_m": 30.0,
        "gap_rear_m": row["gap_rear_m"],
        "other_speed_mps": 15.0,
        "from_fusion": False,
    }
    assert np.isnan(row["gap_rear_m"])  # no follower behind when following
