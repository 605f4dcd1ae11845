"""Frame transforms, age compensation and range projection, checked by hand."""

import numpy as np
import pytest

from desim.fusion import predict_to, to_local, to_range, vectors_to_local
from desim.perception import ekf

SENDER = (10.0, 0.0, np.pi / 2)  # at (10, 0), heading north
NETWORK = (0.0, 0.0, 0.0)


def test_point_and_covariance_by_90_deg_and_translation():
    # 1 m ahead of a north-facing sender at (10, 0) is (10, 1); its along-track variance 4 turns north.
    xy, cov = to_local([[1.0, 0.0]], [np.diag([4.0, 1.0])], SENDER, NETWORK)
    assert xy == pytest.approx(np.array([[10.0, 1.0]]))
    assert cov[0] == pytest.approx(np.diag([1.0, 4.0]))
    # R = [[0, -1], [1, 0]]; R [[2, 1], [1, 3]] R^T = [[3, -1], [-1, 2]] (multiplied out by hand)
    _, cov = to_local([[1.0, 0.0]], [[[2.0, 1.0], [1.0, 3.0]]], SENDER, NETWORK)
    assert cov[0] == pytest.approx(np.array([[3.0, -1.0], [-1.0, 2.0]]))


def test_between_two_rotated_frames_and_back():
    # Local agent at the origin heading west: network (10, 1) is 10 m behind and 1 m to the right.
    local = (0.0, 0.0, np.pi)
    xy, cov = to_local([[1.0, 0.0]], [np.diag([4.0, 1.0])], SENDER, local)
    assert xy == pytest.approx(np.array([[-10.0, -1.0]]))
    assert cov[0] == pytest.approx(np.diag([1.0, 4.0]))
    back_xy, back_cov = to_local(xy, cov, local, SENDER)
    assert back_xy == pytest.approx(np.array([[1.0, 0.0]]))
    assert back_cov[0] == pytest.approx(np.diag([4.0, 1.0]))


def test_per_point_poses_are_vectorised():
    poses = np.array([SENDER, (0.0, 5.0, 0.0)])
    xy, _ = to_local([[1.0, 0.0], [1.0, 0.0]], np.stack([np.eye(2)] * 2), poses, NETWORK)
    assert xy == pytest.approx(np.array([[10.0, 1.0], [1.0, 5.0]]))


def test_velocities_rotate_only():
    assert vectors_to_local([[5.0, 0.0]], SENDER, NETWORK) == pytest.approx(np.array([[0.0, 5.0]]))


NO_VEL_COV = np.zeros((1, 2, 2))


def test_constant_velocity_prediction():
    # 0.5 s at 10 m/s east: 5 m; variance + q dt^3 / 3 = 2 * 0.125 / 3 per axis.
    xy, cov = predict_to([[0.0, 0.0]], [[10.0, 0.0]], [np.eye(2)], NO_VEL_COV, NO_VEL_COV, 0.5, q_m2ps3=2.0)
    assert xy == pytest.approx(np.array([[5.0, 0.0]]))
    assert cov[0] == pytest.approx((1.0 + 2.0 * 0.125 / 3.0) * np.eye(2))
    none = np.zeros((2, 2, 2))
    xy, cov = predict_to(
        np.zeros((2, 2)), [[1.0, 0.0], [0.0, 2.0]], np.stack([np.eye(2)] * 2), none, none, [0.0, 1.0], 3.0
    )
    assert xy == pytest.approx(np.array([[0.0, 0.0], [0.0, 2.0]]))
    assert cov[:, 0, 0] == pytest.approx([1.0, 2.0])
    with pytest.raises(ValueError, match="age_s"):
        predict_to([[0.0, 0.0]], [[1.0, 0.0]], [np.eye(2)], NO_VEL_COV, NO_VEL_COV, -0.1, 1.0)


def random_state_covariances(n: int, rng) -> np.ndarray:
    a = rng.normal(0.0, 1.0, (n, 4, 4))
    return a @ a.transpose(0, 2, 1) + 0.1 * np.eye(4)


def test_prediction_is_the_trackers_with_the_velocity_uncertainty():
    # the position block of the EKF's own predict (desim.perception.ekf, block-wise F P F^T + Q)
    rng = np.random.default_rng(3)
    P = random_state_covariances(50, rng)
    x = rng.normal(0.0, 10.0, (50, 4))
    dt = rng.uniform(0.0, 1.5, 50)
    xy, cov = predict_to(x[:, :2], x[:, 2:], P[:, :2, :2], P[:, 2:, 2:], P[:, :2, 2:], dt, 0.4)
    x_ekf, P_ekf = ekf.predict(x, P, dt, 0.4)
    np.testing.assert_allclose(xy, x_ekf[:, :2], atol=1e-12)
    np.testing.assert_allclose(cov, P_ekf[:, :2, :2], rtol=1e-12, atol=1e-12)


def test_prediction_covers_sampled_states():
    # Monte Carlo: 40,000 states drawn from a correlated P and moved 1.2 s at their own velocity (q = 0)
    rng = np.random.default_rng(11)
    P = random_state_covariances(1, rng)[0]
    states = rng.multivariate_normal(np.zeros(4), P, 40_000)
    moved = states[:, :2] + 1.2 * states[:, 2:]
    _, cov = predict_to([[0.0, 0.0]], [[0.0, 0.0]], [P[:2, :2]], [P[2:, 2:]], [P[:2, 2:]], 1.2, 0.0)
    empirical = np.cov(moved.T)
    np.testing.assert_allclose(empirical, cov[0], rtol=0.05, atol=0.05 * np.abs(cov[0]).max())


def test_range_and_its_variance():
    # Line of sight to (3, 4) is u = (0.6, 0.8): var = 0.36 * 1 + 0.64 * 4 = 2.92.
    range_m, var_m2 = to_range([[3.0, 4.0], [0.0, 0.0]], [np.diag([1.0, 4.0])] * 2)
    assert range_m == pytest.approx([5.0, 0.0])
    assert var_m2 == pytest.approx([2.92, 2.5])
    range_m, _ = to_range([[13.0, 4.0]], [np.eye(2)], sensor_xy=(10.0, 0.0))
    assert range_m == pytest.approx([5.0])
