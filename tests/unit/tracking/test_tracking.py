import numpy as np
import pytest

from desim.config import PerceptionSection
from desim.perception import ekf, tracking
from desim.perception.tracking import Measurements, TrackTable, greedy_assign, same_owner_pairs
from tests.unit.tracking import array_ekf

Q_M2PS3 = ekf.process_noise_q_m2ps3(0.1)  # the tracker's at 10 Hz sensing (thesis 4.1)

SIGMA = np.array([0.3, 0.005])  # range m, bearing rad: test values, angle error low as in thesis 4.1
R = np.diag(SIGMA**2)
DT_S = 0.1  # thesis 4.1: 10 Hz scans


def scan(rng, owners, sensors_xy, targets_xy):
    """Range-bearing measurements of targets_xy[i] by owners[i] from sensors_xy[i]; rng None: noise-free."""
    owners, sensors_xy, targets_xy = np.asarray(owners), np.atleast_2d(sensors_xy), np.atleast_2d(targets_xy)
    d = targets_xy - sensors_xy
    z = np.column_stack((np.hypot(d[:, 0], d[:, 1]), np.arctan2(d[:, 1], d[:, 0])))
    z = z if rng is None else z + rng.normal(0, SIGMA, z.shape)
    return Measurements(
        owners, z[:, 0], z[:, 1], np.broadcast_to(R, (len(z), 2, 2)), sensors_xy.astype(float)
    )


def no_measurements():
    return Measurements(np.zeros(0, int), np.zeros(0), np.zeros(0), np.zeros((0, 2, 2)), np.zeros((0, 2)))


def test_same_owner_pairs_lists_every_pair_of_equal_owner():
    track_owner, meas_owner = np.array([2, 0, 2, 1, 0, 2]), np.array([0, 2, 3, 0, 2])
    track, meas = same_owner_pairs(track_owner, meas_owner)
    expected = {(t, m) for t in range(6) for m in range(5) if track_owner[t] == meas_owner[m]}
    assert set(zip(track.tolist(), meas.tolist(), strict=True)) == expected and len(track) == len(expected)


def test_greedy_assign_equals_a_sequential_cheapest_first_loop():
    rng = np.random.default_rng(3)
    for _ in range(20):
        track, meas = rng.integers(0, 15, 60), rng.integers(0, 12, 60)
        cost = rng.integers(0, 20, 60).astype(float)  # ties included
        expected, used_t, used_m = set(), set(), set()
        for i in np.argsort(cost, kind="stable"):
            if track[i] not in used_t and meas[i] not in used_m:
                expected.add((track[i], meas[i]))
                used_t.add(track[i])
                used_m.add(meas[i])
        got_t, got_m = greedy_assign(track, meas, cost)
        assert set(zip(got_t.tolist(), got_m.tolist(), strict=True)) == expected


def test_birth_from_an_unassigned_measurement():
    table = TrackTable(Q_M2PS3)
    sensor = np.array([5.0, -2.0])
    m = Measurements(np.array([4]), np.array([20.0]), np.array([np.pi / 2]), R[None], sensor[None])
    table.step(0.0, m)
    assert table.owner.tolist() == [4] and table.hits.tolist() == [1] and not table.is_confirmed[0]
    np.testing.assert_allclose(table.x[0], [5.0, 18.0, 0.0, 0.0], atol=1e-12)
    # bearing pi/2: x is across the beam (r sigma_b), y along it (sigma_r)
    np.testing.assert_allclose(table.P[0, :2, :2], np.diag([(20 * SIGMA[1]) ** 2, SIGMA[0] ** 2]), atol=1e-12)
    np.testing.assert_allclose(np.diag(table.P[0])[2:], tracking.SIGMA_V_BIRTH_MPS**2)
    # a measurement far from that track births a second one; the first is missed
    table.step(DT_S, scan(np.random.default_rng(0), [4], sensor, [5.0, -40.0]))
    assert table.track_id.tolist() == [0, 1] and table.misses.tolist() == [1, 0]


def test_straight_moving_target_is_confirmed_and_within_3_sigma():
    rng = np.random.default_rng(11)
    table = TrackTable(Q_M2PS3)
    target, v = np.array([30.0, 10.0]), np.array([12.0, -3.0])
    sensor, v_sensor = np.array([0.0, 0.0]), np.array([8.0, 0.0])  # the AV moves too
    for k in range(21):  # birth, then 20 updates
        t = k * DT_S
        table.step(t, scan(rng, [0], sensor + v_sensor * t, target + v * t))
    g = table.confirmed(0)
    assert len(g.track_ids) == 1 and len(table.x) == 1
    err = table.x[0] - np.concatenate((target + v * 2.0, v))
    assert np.all(np.abs(err) < 3 * np.sqrt(np.diag(table.P[0]))), (err, np.sqrt(np.diag(table.P[0])))
    np.testing.assert_allclose(g.xy_m[0], table.x[0, :2])
    assert g.age_s[0] == 0.0


def test_confirmed_tracks_asked_for_a_later_instant_are_predicted_and_aged_to_it():
    rng = np.random.default_rng(5)
    table = TrackTable(Q_M2PS3)
    for k in range(6):  # confirmed after 3 hits
        table.step(k * DT_S, scan(rng, [0], [0.0, 0.0], [40.0 + 20.0 * k * DT_S, 3.0]))
    now = table.confirmed(0)
    assert table.confirmed(0, at_s=table.t_s).xy_m.tolist() == now.xy_m.tolist()  # at the table's time
    later = table.confirmed(0, at_s=table.t_s + 0.3)
    # constant velocity: x + 0.3 v; position variance grows by at least q dt^3 / 3 (CWNA) per axis
    np.testing.assert_allclose(later.xy_m, now.xy_m + 0.3 * now.vel_mps, atol=1e-12)
    grown = np.diag(later.cov_m2[0]) - np.diag(now.cov_m2[0])
    assert np.all(grown >= table.q_m2ps3 * 0.3**3 / 3 - 1e-12)
    np.testing.assert_allclose(later.age_s, now.age_s + 0.3)
    np.testing.assert_array_equal(later.vel_mps, now.vel_mps)


def test_crossing_targets_keep_separate_ids():
    rng = np.random.default_rng(5)
    table = TrackTable(Q_M2PS3)
    start = np.array([[0.0, -20.0], [-25.0, 0.0]])  # paths cross at the origin 0.5 s apart, 3.5 m at closest
    v = np.array([[0.0, 10.0], [10.0, 0.0]])
    sensor = np.array([10.0, -30.0])
    ids_at = {}
    for k in range(41):
        t = k * DT_S
        table.step(t, scan(rng, [0, 0], [sensor, sensor], start + v * t))
        if k in (10, 40):
            g = table.confirmed(0)
            truth = start + v * t
            nearest = np.argmin(np.linalg.norm(g.xy_m[:, None] - truth[None], axis=2), axis=0)
            ids_at[k] = g.track_ids[nearest].tolist()
            assert len(g.track_ids) == 2
            np.testing.assert_allclose(g.xy_m[nearest], truth, atol=1.0)
    assert ids_at[10] == ids_at[40] and len(set(ids_at[40])) == 2


def test_target_unseen_for_k_scans_is_deleted():
    table = TrackTable(Q_M2PS3)
    for k in range(20):
        table.step(k * DT_S, scan(None, [0], [0.0, 0.0], [20.0 + k, 5.0]))  # noise-free: hit every scan
    assert table.is_confirmed.tolist() == [True]
    for k in range(20, 20 + tracking.DELETE_MISSES - 1):
        table.step(k * DT_S, no_measurements())
    assert table.misses.tolist() == [tracking.DELETE_MISSES - 1]
    assert table.confirmed(0).age_s[0] == pytest.approx((tracking.DELETE_MISSES - 1) * DT_S)
    table.step((20 + tracking.DELETE_MISSES - 1) * DT_S, no_measurements())
    assert len(table.x) == 0


def test_tentative_track_with_exploding_covariance_is_deleted_before_k_misses():
    table = TrackTable(Q_M2PS3)
    table.step(0.0, scan(np.random.default_rng(0), [0], [0.0, 0.0], [20.0, 0.0]))
    steps = 0
    while len(table.x):
        steps += 1
        table.step(steps * DT_S, no_measurements())
    assert steps < tracking.DELETE_MISSES  # velocity variance SIGMA_V_BIRTH^2 blows the position trace up


def test_owners_never_take_each_others_measurements():
    table = TrackTable(Q_M2PS3)
    targets, v = np.array([[20.0, 5.0], [25.0, -5.0]]), np.array([10.0, 0.0])
    sensors = np.array([[0.0, 0.0], [2.0, 1.0], [2.0, 1.0], [0.0, 0.0]])  # AVs 0 and 1 both see both targets
    for k in range(10):  # noise-free (rng None), so every measurement gates with its own owner's track
        table.step(k * DT_S, scan(None, [0, 1, 1, 0], sensors, (targets + v * k * DT_S)[[0, 0, 1, 1]]))
    assert np.bincount(table.owner).tolist() == [2, 2] and table.hits.tolist() == [10] * 4
    # only AV 1 measures: AV 0's tracks are missed, AV 1's updated
    table.step(1.0, scan(None, [1, 1], sensors[1:3], targets + v * 1.0))
    assert np.all(table.misses[table.owner == 0] == 1) and np.all(table.hits[table.owner == 1] == 11)
    # AV 7 measures exactly where AV 0 predicts its first target: a birth for AV 7, a miss for AV 0
    table.step(1.1, scan(None, [7], sensors[0], targets[0] + v * 1.1))
    assert table.owner.tolist() == [0, 1, 1, 0, 7] and table.hits.tolist() == [10, 11, 11, 10, 1]
    assert table.misses.tolist() == [2, 1, 1, 2, 0]


def test_empty_table_and_empty_scan_step():
    table = TrackTable(Q_M2PS3)
    table.step(0.0, no_measurements())
    assert len(table.x) == 0 and len(table.confirmed(0).track_ids) == 0


def range_offset_measurement(table, now_s, d2):
    """AV 0's noise-free measurement of its track 0, pushed out in range to squared distance d2."""
    x, P = ekf.predict(table.x[:1], table.P[:1], now_s - table.t_s, Q_M2PS3)
    sensor = np.zeros((1, 2))
    h, _ = array_ekf.measure(x[:, :2], sensor)
    _, S = array_ekf.innovation(x[:, :2], P[:, :2, :2], h, R[None], sensor)
    dr = np.sqrt(d2 / np.linalg.inv(S[0])[0, 0])
    return Measurements(np.array([0]), h[:, 0] + dr, h[:, 1], R[None], sensor)


def test_measurement_just_outside_a_missed_tracks_gate_births_nothing():
    table = TrackTable(Q_M2PS3)
    for k in range(10):
        table.step(k * DT_S, scan(None, [0], [0.0, 0.0], [20.0 + k, 5.0]))
    table.step(1.0, range_offset_measurement(table, 1.0, 12.0))  # between GATE_CHI2 and NO_BIRTH_CHI2
    assert len(table.x) == 1 and table.misses.tolist() == [1]
    table.step(1.1, range_offset_measurement(table, 1.1, 30.0))  # beyond NO_BIRTH_CHI2: a new target
    assert len(table.x) == 2 and table.misses.tolist() == [2, 0]


def test_step_back_in_time_is_refused():
    table = TrackTable(Q_M2PS3)
    table.step(1.0, no_measurements())
    with pytest.raises(ValueError, match="before"):
        table.step(0.9, no_measurements())


def test_bsm_velocity_update_without_cross_covariance_moves_only_the_velocity():
    x = np.zeros((1, 4))
    P = np.diag([1.0, 1.0, 4.0, 4.0])[None]
    x_post, P_post = ekf.update_velocity(x, P, np.array([[10.0, 0.0]]), np.eye(2)[None])
    # gain 4 / (4 + 1) = 0.8 per velocity axis; no position-velocity covariance: position unchanged
    np.testing.assert_allclose(x_post[0], [0.0, 0.0, 8.0, 0.0])
    np.testing.assert_allclose(P_post[0], np.diag([1.0, 1.0, 0.8, 0.8]))


def test_bsm_velocity_update_moves_position_through_the_cross_covariance():
    P = np.array([[1.0, 0, 0.5, 0], [0, 1.0, 0, 0.5], [0.5, 0, 1.0, 0], [0, 0.5, 0, 1.0]])[None]
    x_post, P_post = ekf.update_velocity(np.zeros((1, 4)), P, np.array([[2.0, 0.0]]), np.eye(2)[None])
    # S = 1 + 1 = 2: K_x = 0.5 / 2 = 0.25, K_v = 1 / 2 = 0.5; innovation 2 on vx
    np.testing.assert_allclose(x_post[0], [0.5, 0.0, 1.0, 0.0])
    # P_xx = 1 - 0.25 * 0.5 = 0.875, P_xv = 0.5 - 0.25 * 1 = 0.25, P_vv = 1 - 0.5 * 1 = 0.5
    np.testing.assert_allclose(P_post[0, 0, [0, 2]], [0.875, 0.25])
    np.testing.assert_allclose(P_post[0, 2, [0, 2]], [0.25, 0.5])


def test_correct_velocity_labels_the_rows():
    table = TrackTable(Q_M2PS3)
    table._birth(
        np.array([0, 0]),
        np.array([[10.0, 0.0], [20.0, 0.0]]),
        np.tile(np.eye(2) * 1e-4, (2, 1, 1)),
        np.zeros((2, 2)),
        np.full(2, np.nan),
    )
    assert table.label.tolist() == [-1, -1]
    table.correct_velocity(
        np.array([1]), np.array([77]), np.array([[5.0, 0.0]]), np.eye(2)[None], np.array([[6.5, 2.16]])
    )
    assert table.label.tolist() == [-1, 77] and table.x[1, 2] > 0 and table.x[0, 2] == 0
    np.testing.assert_array_equal(table.size_m[1], [6.5, 2.16])  # the BSM's size, kept for the centre
    assert np.isnan(table.size_m[0]).all()


def braking_runs(manoeuvre_q_m2ps3, n: int = 200, seed: int = 21):
    """n independent AVs (one owner each) track a car 20 m aside that drives east at 15 m/s, brakes at
    4.5 m/s^2 from 3 s to 5 s, then drives on; per scan (t_s (80,), and (n, 80) arrays): the velocity's
    NEES, the manoeuvre flag, and whether the AV holds exactly one track (a lost track is reborn)."""
    rng = np.random.default_rng(seed)
    table = TrackTable(Q_M2PS3, manoeuvre_q_m2ps3=manoeuvre_q_m2ps3)
    x_m, v_mps = np.tile([-40.0, 20.0], (n, 1)), 15.0
    owners, sensors = np.arange(n), np.zeros((n, 2))
    t_s = np.arange(80) * DT_S
    nees, flag, single = np.full((n, 80), np.inf), np.zeros((n, 80), bool), np.zeros((n, 80), bool)
    for k, now in enumerate(t_s):
        a_mps2 = -4.5 if 3.0 <= now < 5.0 else 0.0
        table.step(now, scan(rng, owners, sensors, x_m))
        count = np.bincount(table.owner, minlength=n)
        single[:, k] = count == 1
        rows = np.flatnonzero(single[table.owner, k])
        e = table.x[rows, 2:] - [v_mps, 0.0]
        nees[table.owner[rows], k] = np.einsum("ki,kij,kj->k", e, np.linalg.inv(table.P[rows, 2:, 2:]), e)
        flag[table.owner[rows], k] = table.manoeuvre[rows]
        x_m = x_m + [v_mps * DT_S + 0.5 * a_mps2 * DT_S**2, 0.0]
        v_mps += a_mps2 * DT_S
    return t_s, nees, flag, single


def test_a_braking_car_switches_its_track_to_the_manoeuvre_noise():
    # Monte Carlo, 200 AVs with honest measurement noise: the detector's 95 % test on steady driving fires on
    # about 5 % of scans; with the manoeuvre level a braking car's track is kept through the braking far more
    # often and its velocity ellipse holds the truth more often (measured: 5.5 % of steady scans; 109 vs 26
    # of 200 tracks kept throughout; 39 % vs 32 % covered while braking at 4.5 m/s^2, 1.3 sigma of the level)
    q_man = ekf.process_noise_q_m2ps3(DT_S, PerceptionSection().manoeuvre_accel_sigma_mps2)
    t_s, nees, flag, single = braking_runs(q_man)
    _, nees_one, _, single_one = braking_runs(None)
    steady, braking = (t_s >= 1.0) & (t_s < 3.0), (t_s >= 3.0) & (t_s < 5.0)
    held, held_one = single.all(axis=1), single_one.all(axis=1)
    assert 0.01 <= flag[held][:, steady].mean() <= 0.09
    assert held.sum() >= 3 * held_one.sum()
    assert (nees[held][:, braking] <= 5.99).mean() > (nees_one[held_one][:, braking] <= 5.99).mean()
    assert (nees[held][:, steady] <= 5.99).mean() >= 0.95  # steady tracks stay consistent
