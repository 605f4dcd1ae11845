import numpy as np
import pytest
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import ExtendedKalmanFilter

from desim.geometry import wrap_rad
from desim.perception import ekf
from tests.unit.tracking import array_ekf


def hx(x, sensor_xy):
    dx, dy = x[0] - sensor_xy[0], x[1] - sensor_xy[1]
    return np.array([np.hypot(dx, dy), np.arctan2(dy, dx)])


def h_jacobian(x, sensor_xy):
    dx, dy = x[0] - sensor_xy[0], x[1] - sensor_xy[1]
    r2 = dx * dx + dy * dy
    r = np.sqrt(r2)
    return np.array([[dx / r, dy / r, 0.0, 0.0], [-dy / r2, dx / r2, 0.0, 0.0]])


def residual(a, b):
    y = a - b
    y[1] = (y[1] + np.pi) % (
        2 * np.pi
    ) - np.pi  # filterpy-side wrap, written independently of geometry.wrap_rad
    return y


def test_wrap_rad_is_minus_pi_exclusive_pi_inclusive():
    np.testing.assert_allclose(
        wrap_rad(np.array([np.pi, -np.pi, 3 * np.pi, 0.5, -4.0])),
        [np.pi, np.pi, np.pi, 0.5, 2 * np.pi - 4.0],
    )


def test_batched_ekf_matches_filterpy_track_by_track():
    rng = np.random.default_rng(7)
    n, steps, q = 6, 20, 0.7
    dt_s = np.array([0.05, 0.1, 0.1, 0.2, 1 / 30, 0.5])  # each track its own period
    # track 0 runs west of its sensor across the sensor's y: the bearing crosses +-pi
    truth = np.column_stack((rng.uniform(-60, 60, (n, 2)), rng.uniform(-15, 15, (n, 2))))
    truth[0] = [-30.0, -1.0, 1.0, 10.0]
    x = truth + rng.normal(0, [2.0, 2.0, 3.0, 3.0], (n, 4))
    P = np.broadcast_to(np.diag([4.0, 4.0, 9.0, 9.0]), (n, 4, 4)).copy()
    filters = []
    for i in range(n):
        f = ExtendedKalmanFilter(dim_x=4, dim_z=2)
        f.x, f.P = x[i].copy(), P[i].copy()
        f.F = np.eye(4) + np.eye(4, k=2) * dt_s[i]
        f.Q = Q_continuous_white_noise(2, dt_s[i], q, block_size=2, order_by_dim=False)
        filters.append(f)
    crossed = False
    for _ in range(steps):
        truth[:, :2] += dt_s[:, None] * truth[:, 2:]
        x, P = ekf.predict(x, P, dt_s, q)
        for f in filters:
            f.predict()
        rows = np.flatnonzero(rng.random(n) < 0.8)  # a subset of tracks is measured each step
        sensor_xy = truth[rows, :2] + rng.uniform(-40, 40, (len(rows), 2))
        sensor_xy[rows == 0] = truth[0, :2] + [20.0, rng.uniform(-3, 3)]
        sigma = np.column_stack((rng.uniform(0.1, 0.6, len(rows)), rng.uniform(0.002, 0.02, len(rows))))
        R = np.einsum("ki,ij->kij", sigma**2, np.eye(2))
        R[:, 0, 1] = R[:, 1, 0] = 0.3 * sigma[:, 0] * sigma[:, 1]
        d = truth[rows, :2] - sensor_xy
        z = np.column_stack((np.hypot(d[:, 0], d[:, 1]), np.arctan2(d[:, 1], d[:, 0]))) + rng.normal(0, sigma)
        z[:, 1] = wrap_rad(z[:, 1])
        crossed |= bool(np.any(np.abs(z[rows == 0, 1]) > 3.0))
        x[rows], P[rows] = ekf.update(x[rows], P[rows], z, R, sensor_xy)
        for k, i in enumerate(rows):
            filters[i].update(
                z[k], h_jacobian, hx, R=R[k], args=(sensor_xy[k],), hx_args=(sensor_xy[k],), residual=residual
            )
        for i, f in enumerate(filters):
            np.testing.assert_allclose(x[i], f.x, rtol=0, atol=1e-9)
            np.testing.assert_allclose(P[i], f.P, rtol=0, atol=1e-9)
    assert crossed  # the wrap was exercised


def test_predict_noise_is_consistent_when_dt_is_split():
    x, P = np.array([[1.0, 2.0, 3.0, -4.0]]), np.diag([1.0, 2.0, 3.0, 4.0])[None]
    q = ekf.process_noise_q_m2ps3(0.1)
    x1, P1 = ekf.predict(x, P, 0.2, q)
    x2, P2 = ekf.predict(*ekf.predict(x, P, 0.1, q), 0.1, q)
    np.testing.assert_allclose(x1, x2)
    np.testing.assert_allclose(P1, P2)


def test_default_q_gives_sigma_a_times_period_of_velocity_noise_per_period():
    period_s = 0.1  # thesis 4.1: sensors at 10 Hz
    q = ekf.process_noise_q_m2ps3(period_s)
    _, P = ekf.predict(np.zeros((1, 4)), np.zeros((1, 4, 4)), period_s, q)
    assert np.sqrt(P[0, 2, 2]) == pytest.approx(ekf.SIGMA_ACCEL_MPS2 * period_s)


def test_the_compiled_gate_is_the_array_innovation_and_mahalanobis_distance():
    """Every (track, measurement) pair of AVs among vehicles on a road, tracks off by up to metres, with
    spread covariances: the tracker's compiled gate (ekf_core.pair_d2) gives array_ekf.mahalanobis2 of
    array_ekf.innovation (bit for bit where numpy's 2x2 products fuse multiply-adds, as on the CI machine)."""
    from desim.perception import ekf_core

    rng = np.random.default_rng(11)
    n_tracks, n_meas = 400, 500
    truth = np.column_stack((rng.uniform(0, 2000, 600), rng.choice([-3.2, 0.0, 3.2], 600)))
    x = np.zeros((n_tracks, 4))
    x[:, :2] = truth[rng.integers(0, 600, n_tracks)] + rng.normal(0, 1.0, (n_tracks, 2))
    a = rng.normal(0, 0.6, (n_tracks, 4, 4))
    P = a @ a.transpose(0, 2, 1) + 0.01 * np.eye(4)
    seen = rng.integers(0, n_tracks, n_meas)  # each measurement of a tracked vehicle, from up to 100 m
    target = x[seen, :2] + rng.normal(0, 1.5, (n_meas, 2))
    sensor = target + rng.uniform(-100, 100, (n_meas, 2))
    z, _ = array_ekf.measure(target, sensor)
    z[:, 1] = np.where(rng.random(n_meas) < 0.1, z[:, 1] + 2 * np.pi, z[:, 1])  # unwrapped bearings too
    R = np.zeros((n_meas, 2, 2))
    R[:, 0, 0], R[:, 1, 1] = rng.uniform(0.01, 0.2, n_meas), rng.uniform(1e-5, 1e-3, n_meas)
    meas = rng.integers(0, n_meas, n_tracks * 50)
    track = np.where(rng.random(len(meas)) < 0.5, seen[meas], rng.integers(0, n_tracks, len(meas)))
    got = ekf_core.pair_d2(x, P, track, z, R, sensor, meas)
    y, S = array_ekf.innovation(x[track, :2], P[track, :2, :2], z[meas], R[meas], sensor[meas])
    expected = array_ekf.mahalanobis2(y, S)
    assert np.allclose(got, expected, rtol=1e-12, atol=0)
    assert (got <= 9.21).sum() > 1000 and (got > 9.21).sum() > 1000  # both sides of the gate


def test_the_compiled_update_is_the_array_formulation():
    """Tracks of a road scene measured from up to 100 m (bearings wrapped or not): the same posteriors as
    the stacked-array update (bit for bit where numpy's 2x2 products fuse multiply-adds, as on CI)."""
    rng = np.random.default_rng(12)
    n = 3000
    x = np.column_stack((rng.uniform(0, 2000, n), rng.choice([-3.2, 0.0, 3.2], n), rng.normal(20, 5, (n, 2))))
    a = rng.normal(0, 0.7, (n, 4, 4))
    P = a @ a.transpose(0, 2, 1) + 0.01 * np.eye(4)
    sensor = x[:, :2] + rng.uniform(-100, 100, (n, 2))
    z, _ = array_ekf.measure(x[:, :2] + rng.normal(0, 0.5, (n, 2)), sensor)
    z[::7, 1] += 2 * np.pi
    R = np.zeros((n, 2, 2))
    R[:, 0, 0], R[:, 1, 1] = rng.uniform(0.01, 0.2, n), rng.uniform(1e-5, 1e-3, n)
    x_post, P_post = ekf.update(x, P, z, R, sensor)
    x_ref, P_ref = array_ekf.update(x, P, z, R, sensor)
    assert np.allclose(x_post, x_ref, rtol=1e-12, atol=1e-12) and np.allclose(
        P_post, P_ref, rtol=1e-12, atol=1e-12
    )
    assert np.abs(x_post - x).max() > 0.1  # the measurements moved the tracks
