"""What an AV makes of a received superframe: objects predicted from the superframe's time, itself dropped."""

from types import SimpleNamespace

import numpy as np

from desim.fusion.received import OwnBoxes, received_objects
from desim.geometry import Motion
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


def box(x_m, y_m, heading_rad=0.0):
    """A 4.5 m x 1.8 m car at (x, y) heading east (or heading_rad), as (xy (1,2), heading, length, width)."""
    return np.array([[x_m, y_m]]), np.array([heading_rad]), np.array([4.5]), np.array([1.8])


def boxes_at(now_s: float, now_box: tuple, then: dict[float, tuple] | None = None) -> dict:
    """received_objects' own_boxes_at and own_box_now of a receiver whose box is known at the instants of
    `then` (exactly) and now."""
    table = {**(then or {}), now_s: now_box}

    def at(t_s: np.ndarray):
        rows = [table.get(round(float(t), 9)) for t in t_s]
        known = np.array([r is not None for r in rows])
        rows = [r if r is not None else now_box for r in rows]
        return (
            np.concatenate([r[0] for r in rows]),
            *(np.concatenate([r[k] for r in rows]) for k in (1, 2, 3)),
            known,
        )

    return {"own_boxes_at": at, "own_box_now": now_box}


def test_objects_are_predicted_from_the_superframe_time_whatever_their_age():
    # a track coasting for 0.4 s at 20 m/s was already predicted to t_s by its sender: now - t_s = 0.3 s more
    sf = superframe([[10.0, 0.0], [50.0, 3.0]], [[20.0, 0.0], [0.0, -10.0]], [0.4, 0.0])
    r = received_objects(
        [("av1", sf)], 5.3, q_m2ps3=Q_M2PS3, **boxes_at(5.3, box(-100.0, 0.0)), self_gate_m=2.5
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
        [("av1", sf)], 6.0, q_m2ps3=Q_M2PS3, **boxes_at(6.0, now, {5.0: then}), self_gate_m=2.5
    ).itself
    assert itself.tolist() == [True, False]  # the second is 4.1 m to the side of the box then: another car
    itself_without_pose = received_objects(
        [("av1", sf)], 6.0, q_m2ps3=Q_M2PS3, **boxes_at(6.0, now), self_gate_m=2.5
    ).itself
    assert itself_without_pose.tolist() == [False, False]  # 8.25 m ahead of the box now; 4.1 m aside


def test_a_turning_receiver_is_recognised_where_its_sender_last_measured_it():
    # measured at (0, 0) heading north at t = 4.7 s, the receiver then turned east: 0.3 s later it is at
    # (4.5, 0) heading east, but the sender's track, still going north at 15 m/s, sends it at (0, 4.5):
    # 4.2 m from its box at t_s, 0 m from its box at the measurement
    sf = superframe([[0.0, 4.5], [5.0, 4.5]], [[0.0, 15.0], [0.0, 15.0]], [0.3, 0.3])
    then = {5.0: box(4.5, 0.0), 4.7: box(0.0, 0.0, np.pi / 2)}
    itself = received_objects(
        [("av1", sf)], 5.5, q_m2ps3=Q_M2PS3, **boxes_at(5.5, box(12.0, 0.0), then), self_gate_m=2.5
    ).itself
    assert itself.tolist() == [True, False]  # the second was 5 m to the side of it when measured
    at_send_only = received_objects(
        [("av1", sf)],
        5.5,
        q_m2ps3=Q_M2PS3,
        **boxes_at(5.5, box(12.0, 0.0), {5.0: then[5.0]}),
        self_gate_m=2.5,
    ).itself
    assert at_send_only.tolist() == [False, False]


def test_several_superframes_give_the_objects_of_each_as_if_received_alone():
    # two senders' superframes of different ages; the receiver's box was remembered for the first only
    a = superframe([[0.5, 0.2], [40.0, 3.0]], [[10.0, 0.0], [0.0, 5.0]], [0.0, 0.1], t_s=5.0)
    b = superframe(
        [[20.0, 0.0], [80.0, -3.0], [5.0, 5.0]], [[20.0, 0.0], [-5.0, 0.0], [0.0, 0.0]], [0, 0, 0], 5.5
    )
    at = boxes_at(6.0, box(30.0, 0.0), {5.0: box(0.0, 0.0)})
    both = received_objects([("a", a), ("b", b)], 6.0, q_m2ps3=Q_M2PS3, **at, self_gate_m=2.5)
    alone = [
        received_objects([(s, sf)], 6.0, q_m2ps3=Q_M2PS3, **at, self_gate_m=2.5)
        for s, sf in (("a", a), ("b", b))
    ]
    for field in ("xy_m", "vel_mps", "cov_m2", "sensor_xy_m", "sender", "itself"):
        np.testing.assert_array_equal(
            getattr(both, field), np.concatenate([getattr(r, field) for r in alone])
        )
    assert both.itself.tolist() == [True, False, True, False, False]
    assert both.sender.tolist() == ["a", "a", "b", "b", "b"]


def test_own_boxes_interpolate_between_frames_and_now_and_forget_old_ones():
    world = SimpleNamespace(
        ids=["av"],
        index={"av": 0},
        heading_rad=np.array([0.0]),
        length_m=np.array([4.5]),
        width_m=np.array([1.8]),
    )
    boxes = OwnBoxes(window_s=1.0)
    for t_s in (1.0, 1.1, 1.2, 3.0, 3.1):  # driving east at 10 m/s: at x = 10 t
        motion = Motion(t_s, np.array([10.0 * t_s + 0j]), np.array([10.0]), np.array([0.0]), np.array([0.0]))
        world.motion = lambda m=motion: m
        boxes.remember(t_s, world, np.array([0]))
    at = boxes.at("av", box(32.0, 0.0), 3.2)
    xy, heading, length, width, known = at(np.array([1.05, 2.0, 3.05, 3.15, 3.3]))
    assert known.tolist() == [
        False,
        True,
        True,
        True,
        False,
    ]  # the frame at 1.0 s is forgotten (window + 1 s)
    np.testing.assert_allclose(xy[1:4, 0], [20.0, 30.5, 31.5])  # between frames, and the last frame and now
    assert (length == 4.5).all() and (width == 1.8).all()
