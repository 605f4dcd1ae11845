"""The track-consistency grading (desim.truth.consistency) on hand-built cases, and the EKF alone on
simulated constant-velocity targets: honest covariances give a position NEES mean of 2."""

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.stats import chi2

from desim.perception import ekf
from desim.perception.tracking import CONFIRM_HITS, TrackTable
from desim.truth.consistency import CHI2_2DOF_95, ConsistencyAccumulator, TrackConsistency, nees, one_to_one
from tests.unit.tracking import array_ekf


def test_nees_equals_the_quadratic_form_with_the_inverse_on_correlated_covariances():
    """The NEES (adjugate inverses) is e^T inv(P) e with numpy's LAPACK inverse on 500 random correlated SPD
    covariances spanning six decades of scale."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(500, 2, 2)) * 10.0 ** rng.uniform(-3, 3, (500, 1, 1))
    cov = a @ a.transpose(0, 2, 1) + 1e-9 * np.eye(2)
    err = rng.normal(size=(500, 2)) * np.sqrt(np.einsum("kii->k", cov))[:, None]
    want = np.einsum("ki,kij,kj->k", err, np.linalg.inv(cov), err)
    np.testing.assert_allclose(nees(err, cov), want, rtol=1e-8)


def test_nees_and_coverage_of_known_errors():
    cov = np.array([np.diag([4.0, 1.0]), np.diag([1.0, 1.0]), np.diag([0.25, 0.25])])
    err = np.array([[2.0, 1.0], [0.0, 2.0], [1.0, 1.0]])  # NEES 1 + 1, 4, 4 + 4
    np.testing.assert_allclose(nees(err, cov), [2.0, 4.0, 8.0])
    acc = ConsistencyAccumulator()
    acc.add(err, cov, los_m=np.array([[10.0, 0.0], [0.0, 20.0], [30.0, 0.0]]))
    s = acc.summary()
    assert s["track_consistency_samples"] == 3
    assert s["track_nees_mean"] == pytest.approx(14 / 3, abs=1e-4)
    assert s["track_ellipse95_pct"] == pytest.approx(200 / 3, abs=1e-3)  # 8 > 5.991
    assert s["track_sigma_los_m_q10_q50_q90"] == [0.51, 1.01, 2.01]  # bins' upper edges of 0.5, 1, 2
    assert s["track_range_m_q10_q50_q90"] == [11.0, 21.0, 31.0]


def test_empty_accumulator_gives_none():
    assert ConsistencyAccumulator().summary()["track_nees_mean"] is None


def test_one_to_one_keeps_cheapest_assignment():
    # tracks 0, 1 both near key 7; track 1 also near key 8: the optimum is 0-7, 1-8 (greedy would take 1-7)
    track, key, cost = np.array([0, 1, 1, 2]), np.array([7, 7, 8, 9]), np.array([1.0, 0.9, 1.5, 0.3])
    assert one_to_one(track, key, cost).tolist() == [0, 2, 3]


def _world(xy_m, bad=False):
    n = len(xy_m)
    return SimpleNamespace(
        ids=[f"v{i}" for i in range(n)],
        n=n,
        x_m=np.array(xy_m, float)[:, 0],
        y_m=np.array(xy_m, float)[:, 1],
        heading_rad=np.zeros(n),
        length_m=np.full(n, 5.0),
        width_m=np.full(n, 1.8),
        bad_sensor=np.full(n, bad),
    )


def _perception(track_xy_m, pos_var_m2):
    """AV v0 owning confirmed point-target tracks (no centre offset) at track_xy_m."""
    t = TrackTable(0.1)
    k = len(track_xy_m)
    t.owner, t.track_id = np.zeros(k, int), np.arange(k)
    t.x = np.column_stack((np.array(track_xy_m, float), np.zeros((k, 2))))
    t.P = np.broadcast_to(np.diag([pos_var_m2, pos_var_m2, 1.0, 1.0]), (k, 4, 4)).copy()
    t.hits, t.misses, t.age_s = np.full(k, CONFIRM_HITS), np.zeros(k, int), np.zeros(k)
    t.label, t.span_m, t.los_rad = np.full(k, -1), np.full(k, np.nan), np.zeros(k)
    t.range_m, t.size_m = np.full(k, 10.0), np.full((k, 2), np.nan)
    t.offsets = np.zeros((k, 4))
    return SimpleNamespace(tracks=t, owner={"v0": 0})


def test_grading_counts_gated_tracks_only():
    world = _world([[0.0, 0.0], [20.0, 0.0], [40.0, 0.0]], bad=True)
    # 1 m off v1's centre (inside its box); 2 m beyond v2's rear bumper: outside the 1.5 m gate
    perception = _perception([[21.0, 0.0], [35.5, 0.0]], pos_var_m2=1.0)
    grading = TrackConsistency(world=world, perception=perception)
    grading.on_frame(0.1, np.array([0]))
    s = grading.summary()
    assert s["track_consistency_samples"] == 1
    assert s["track_nees_mean"] == pytest.approx(1.0)
    assert s["track_ellipse95_pct"] == 100.0
    assert s["track_bad_sensor_consistency_samples"] == 1


def test_ekf_is_consistent_on_constant_velocity_targets():
    """Seeded Monte Carlo: 500 targets under CWNA (q of the 10 Hz sensing period), 40 range-bearing scans
    at the configured noise; the position NEES of the last step summed over runs is chi-square(1000)."""
    rng = np.random.default_rng(12)
    n, steps, dt_s = 500, 40, 0.1
    q = ekf.process_noise_q_m2ps3(dt_s)
    sensor = np.zeros((n, 2))
    R = np.broadcast_to(
        np.diag([0.03**2, 1e-4**2]), (n, 2, 2)
    )  # the configured range and angle sigmas (perception.sigma_m, angle_sigma_rad)
    truth = np.column_stack((rng.uniform(20, 80, (n, 2)), rng.normal(0, 10, (n, 2))))
    P = np.broadcast_to(np.diag([1.0, 1.0, 25.0, 25.0]), (n, 4, 4)).copy()
    x = truth + np.einsum("kij,kj->ki", np.linalg.cholesky(P), rng.standard_normal((n, 4)))
    _, Q = ekf.predict(np.zeros((1, 4)), np.zeros((1, 4, 4)), dt_s, q)
    L_Q, L_R = np.linalg.cholesky(Q[0]), np.linalg.cholesky(R[0])
    for _ in range(steps):
        truth[:, :2] += dt_s * truth[:, 2:]
        truth += rng.standard_normal((n, 4)) @ L_Q.T
        x, P = ekf.predict(x, P, dt_s, q)
        h, _ = array_ekf.measure(truth[:, :2], sensor)
        x, P = ekf.update(x, P, h + rng.standard_normal((n, 2)) @ L_R.T, R, sensor)
    total = nees(x[:, :2] - truth[:, :2], P[:, :2, :2]).sum()
    assert chi2.ppf(0.001, 2 * n) <= total <= chi2.ppf(0.999, 2 * n)
    assert (nees(x[:, :2] - truth[:, :2], P[:, :2, :2]) <= CHI2_2DOF_95).mean() == pytest.approx(
        0.95, abs=0.03
    )
