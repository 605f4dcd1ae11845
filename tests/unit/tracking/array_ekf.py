"""The EKF's measurement, gate and update by stacked numpy arrays: the formulation that
desim.perception.ekf_core's compiled passes repeat (the tests compare them), and the measurement model
the tests draw measurements from."""

import numpy as np

from desim.geometry import inv2, wrap_rad
from desim.perception.ekf import transposed

_MINUS_PLUS = np.array([-1.0, 1.0])


def measure(xy_m: np.ndarray, sensor_xy_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """h = [range_m, bearing_rad] (k,2) of positions (k,2) and its Jacobian in x, y (k,2,2)."""
    d = xy_m - sensor_xy_m
    dx, dy = d.T
    r2 = dx**2 + dy**2
    h = np.empty((len(d), 2))
    h[:, 0] = r = np.sqrt(r2)
    h[:, 1] = np.arctan2(dy, dx)
    Hxy = np.empty((len(d), 2, 2))
    Hxy[:, 0] = d / r[:, None]
    Hxy[:, 1] = d[:, ::-1] * _MINUS_PLUS / r2[:, None]  # [-dy, dx] / r2
    return h, Hxy


def residual(z: np.ndarray, h: np.ndarray) -> np.ndarray:
    """z - h (k,2) with the bearing difference wrapped to (-pi, pi]."""
    y = z - h
    y[:, 1] = wrap_rad(y[:, 1])
    return y


def innovation(
    xy_m: np.ndarray, P_xy: np.ndarray, z: np.ndarray, R: np.ndarray, sensor_xy_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Innovation y (k,2) and its covariance S (k,2,2) from the state's position (h ignores velocity)."""
    h, Hxy = measure(xy_m, sensor_xy_m)
    return residual(z, h), Hxy @ P_xy @ transposed(Hxy) + R


def mahalanobis2(y: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Squared Mahalanobis distance y^T S^-1 y per row (k,)."""
    return np.einsum("ki,kij,kj->k", y, inv2(S), y)


def update(x, P, z, R, sensor_xy_m):
    """The Kalman update of the measured tracks (ekf.update's formulation)."""
    h, Hxy = measure(x[:, :2], sensor_xy_m)
    PHt = P[:, :, :2] @ transposed(Hxy)
    K = PHt @ inv2(Hxy @ PHt[:, :2] + R)
    P_post = P - K @ transposed(PHt)
    return x + np.einsum("kij,kj->ki", K, residual(z, h)), 0.5 * (P_post + transposed(P_post))
