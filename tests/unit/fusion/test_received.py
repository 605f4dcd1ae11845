"""What an AV makes of a received superframe: objects predicted from the superframe's time, itself dropped."""

import numpy as np

from desim.fusion.received import received_objects
from desim.messages import Superframe

Q_M2PS3 = 0.5  # test value


def superframe(xy_m, vel_mps, age_s, t_s=5.0):
    k = len(xy_m)
    return Superframe(
        sender_id=1,
        t_s=t_s,
        ref_x_m=0.0,
        ref_y_m=0.0,
        ref_heading_rad=0.0,
        object_ids=np.arange(k),
        xy_m=np.array(xy_m, float),
        vel_mps=np.array(vel_mps, float),
        cov_m2=np.tile(np.eye(2), (k, 1, 1)),
        vel_cov_m2ps2=np.zeros((k, 2, 2)),
        pos_vel_cov_m2ps=np.zeros((k, 2, 2)),
        age_s=np.array(age_s, float),
        obj_type=np.zeros(k, int),
    )


def box(x_m, y_m):
    """A 4.5 m x 1.8 m car heading east at (x, y), as (xy (1,2), heading, length, width)."""
    return np.array([[x_m, y_m]]), np.array([0.0]), np.array([4.5]), np.array([1.8])


def test_objects_are_predicted_from_the_superframe_time_whatever_their_age():
    # a track coasting for 0.4 s at 20 m/s was already predicted to t_s by its sender: now - t_s = 0.3 s more
    sf = superframe([[10.0, 0.0], [50.0, 3.0]], [[20.0, 0.0], [0.0, -10.0]], [0.4, 0.0])
    r = received_objects(
        [("av1", sf, None)], 5.3, q_m2ps3=Q_M2PS3, own_box_now=box(-100.0, 0.0), self_gate_m=2.5
    )
    xy_m, cov_m2 = r.xy_m, r.cov_m2
    np.testing.assert_allclose(xy_m, [[16.0, 0.0], [50.0, 0.0]], atol=1e-12)
    np.testing.assert_allclose(cov_m2[:, 0, 0], 1.0 + Q_M2PS3 * 0.3**3 / 3)  # CWNA growth over 0.3 s


def test_the_receiver_is_recognised_by_where_it_was_when_the_superframe_was_sent():
    # the sender's track of the receiver (at x = 0 at t_s) carries a 10 m/s velocity error: predicted 1 s on,
    # it lands 8.25 m ahead of the receiver's box now (receiver at x = 30) but sat on the box then
    sf = superframe([[0.5, 0.2], [0.5, 5.0]], [[40.0, 0.0], [30.0, 0.0]], [0.0, 0.0])
    then, now = box(0.0, 0.0), box(30.0, 0.0)
    itself = received_objects(
        [("av1", sf, then)], 6.0, q_m2ps3=Q_M2PS3, own_box_now=now, self_gate_m=2.5
    ).itself
    assert itself.tolist() == [True, False]  # the second is 4.1 m to the side of the box then: another car
    itself_without_pose = received_objects(
        [("av1", sf, None)], 6.0, q_m2ps3=Q_M2PS3, own_box_now=now, self_gate_m=2.5
    ).itself
    assert itself_without_pose.tolist() == [False, False]  # 8.25 m ahead of the box now; 4.1 m aside


def test_several_superframes_give_the_objects_of_each_as_if_received_alone():
    # two senders' superframes of different ages; the receiver's box was remembered for the first only
    a = superframe([[0.5, 0.2], [40.0, 3.0]], [[10.0, 0.0], [0.0, 5.0]], [0.0, 0.1], t_s=5.0)
    b = superframe(
        [[20.0, 0.0], [80.0, -3.0], [5.0, 5.0]], [[20.0, 0.0], [-5.0, 0.0], [0.0, 0.0]], [0, 0, 0], 5.5
    )
    then, now = box(0.0, 0.0), box(30.0, 0.0)
    both = received_objects(
        [("a", a, then), ("b", b, None)], 6.0, q_m2ps3=Q_M2PS3, own_box_now=now, self_gate_m=2.5
    )
    alone = [
        received_objects([(s, sf, t)], 6.0, q_m2ps3=Q_M2PS3, own_box_now=now, self_gate_m=2.5)
        for s, sf, t in (("a", a, then), ("b", b, None))
    ]
    for field in ("xy_m", "vel_mps", "cov_m2", "sensor_xy_m", "sender", "itself"):
        np.testing.assert_array_equal(
            getattr(both, field), np.concatenate([getattr(r, field) for r in alone])
        )
    assert both.itself.tolist() == [True, False, True, False, False]
    assert both.sender.tolist() == ["a", "a", "b", "b", "b"]
