"""What an AV makes of a received superframe: objects predicted from the superframe's time, itself dropped."""

from types import SimpleNamespace

import numpy as np

from desim.fusion.received import OwnBoxes, received_objects
from desim.fusion.transform import predict_to
from desim.geometry import Motion, box_distance_m, box_distance_pairs_m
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
    """received_objects' own_poses and own_box_now of a receiver whose box was `then` (t_s -> box) and
    is `now_box` now."""
    rows = sorted({**(then or {}), now_s: now_box}.items())
    table = np.array([(t, b[0][0, 0], b[0][0, 1], b[1][0], b[2][0], b[3][0]) for t, b in rows])
    return {"own_poses": table, "own_box_now": now_box}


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
    at = boxes_at(6.0, box(30.0, 0.0), {5.0: box(0.0, 0.0), 5.5: box(20.0, 0.0)})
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


def test_own_boxes_keep_the_frames_of_the_window_and_now():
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
    table = boxes.table("av", box(32.0, 0.0), 3.2)
    np.testing.assert_array_equal(table[:, 0], [1.1, 1.2, 3.0, 3.1, 3.2])  # the frame at 1.0 s is forgotten
    np.testing.assert_allclose(table[:, 1], [11.0, 12.0, 30.0, 31.0, 32.0])  # the frames' centres, now's box
    assert (table[:, 3:] == [0.0, 4.5, 1.8]).all()


def test_the_compiled_pass_gives_the_array_forms_results():
    """received_core against predict_to (numpy's prediction) and desim.geometry's distances, on random
    superframes around a receiver whose poses are known for part of the window."""
    rng = np.random.default_rng(11)
    times = np.array([4.2, 4.3, 4.4, 4.5, 4.6, 4.7, 4.8, 4.9, 5.0])
    sizes = np.resize([[4.5, 1.8], [12.0, 2.5]], (9, 2))  # each row its own box: the right row matters
    poses = np.column_stack((times, 10 * times, 0.3 * times, rng.uniform(-0.5, 0.5, 9), sizes))
    now_box = box(50.0, 1.5, 0.25)
    sfs = []
    for s in range(12):
        k = int(rng.integers(0, 30))
        xy = np.column_stack((rng.uniform(30, 60, k), rng.uniform(-3, 5, k)))
        a = rng.normal(size=(k, 2, 2)) * 0.5
        sfs.append(
            (
                f"s{s}",
                Superframe(
                    sender_id=s, t_s=float(rng.choice(times) if s % 3 == 0 else rng.uniform(4.0, 5.0)),
                    ref_x_m=float(rng.uniform(0, 90)),
                    ref_y_m=0.0, ref_heading_rad=0.0, object_ids=np.arange(k), xy_m=xy,
                    vel_mps=rng.normal(10, 3, (k, 2)), cov_m2=a @ a.transpose(0, 2, 1) + np.eye(2) * 0.1,
                    vel_cov_m2ps2=a @ a.transpose(0, 2, 1), pos_vel_cov_m2ps=rng.normal(size=(k, 2, 2)) * 0.1,
                    age_s=rng.uniform(0, 0.5, k), obj_type=np.zeros(k, int),
                ),
            )
        )  # fmt: skip
    for table in (poses, poses[-1:]):  # frames over the window, or only now
        _compare_with_array_forms(sfs, table, now_box)


def _compare_with_array_forms(sfs, poses, now_box):
    times = poses[:, 0]
    r = received_objects(sfs, 5.0, q_m2ps3=Q_M2PS3, own_poses=poses, own_box_now=now_box, self_gate_m=2.5)
    cat = {
        name: np.concatenate([getattr(sf, name) for _, sf in sfs])
        for name in ("xy_m", "vel_mps", "cov_m2", "vel_cov_m2ps2", "pos_vel_cov_m2ps", "age_s")
    }
    t_sent = np.concatenate([np.full(len(sf.xy_m), sf.t_s) for _, sf in sfs])
    xy, cov = predict_to(cat["xy_m"], cat["vel_mps"], cat["cov_m2"], cat["vel_cov_m2ps2"],
                         cat["pos_vel_cov_m2ps"], 5.0 - t_sent, Q_M2PS3)  # fmt: skip
    np.testing.assert_array_equal(r.xy_m, xy)
    np.testing.assert_array_equal(r.cov_m2, cov)
    np.testing.assert_array_equal(r.vel_mps, cat["vel_mps"])
    # the self gate as arrays: np.interp of the centre, heading and size of the first pose not earlier
    gated, known_at_either = np.zeros(len(xy), bool), np.zeros(len(xy), bool)
    taken_back = cat["xy_m"] - cat["vel_mps"] * cat["age_s"][:, None]
    for instants, points in ((t_sent, cat["xy_m"]), (t_sent - cat["age_s"], taken_back)):
        later = np.minimum(np.searchsorted(times, instants), len(times) - 1)
        centre = np.column_stack(
            (np.interp(instants, times, poses[:, 1]), np.interp(instants, times, poses[:, 2]))
        )
        known = (instants >= times[0]) & (instants <= times[-1])
        d = box_distance_pairs_m(points, centre, poses[later, 3], poses[later, 4], poses[later, 5])
        gated |= known & (d <= 2.5)
        known_at_either |= known
    gated |= ~known_at_either & (box_distance_m(xy, *now_box)[:, 0] <= 2.5)
    np.testing.assert_array_equal(r.itself, gated)
    assert r.itself.any()
