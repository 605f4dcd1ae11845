"""Batched extended Kalman filter: N independent tracks, one array operation per step.

The EKF of thesis 3.2.2 (predict mu = g(mu), Sigma = G Sigma G^T + noise; gain, correct) for
vehicles seen by a range-bearing sensor (the LIDAR of thesis 4.1). State per track
[x_m, y_m, vx_mps, vy_mps] in the fixed world frame. Motion: constant velocity with continuous
white-noise acceleration of power spectral density q (m^2/s^3) per axis, the CWNA model of
Bar-Shalom, Li & Kirubarajan, "Estimation with Applications to Tracking and Navigation" (2001)
6.2.2; it stays consistent when dt varies (two steps of dt/2 add the same noise as one of dt).
Measurement z = [range_m, bearing_rad] from a sensor at a known world position, bearing in the
world frame: a caller measuring bearing relative to the vehicle adds the vehicle's heading first.
The covariance update is the thesis' (I - K H) P, symmetrised: unsymmetrised, its rounding
asymmetry grew ~10x every 5 steps in benchmarks/ekf_batch.py (1e-4 after 50); symmetrised it stays
within 1e-13 of the Joseph form filterpy uses, at about half the Joseph form's cost.
Section numbers of Bar-Shalom et al. are from memory, not checked against the book.
"""

import numpy as np

from desim.config import PerceptionSection
from desim.geometry import inv2
from desim.perception import ekf_core

SIGMA_ACCEL_MPS2 = PerceptionSection().accel_sigma_mps2
"""For direct callers: the scenario default (perception.accel_sigma_mps2, with its source)."""


def process_noise_q_m2ps3(sensing_period_s: float, sigma_accel_mps2: float = SIGMA_ACCEL_MPS2) -> float:
    """CWNA power spectral density q whose velocity noise over one sensing period is sigma_a T
    (sqrt(q T) = sigma_a T, so q = sigma_a^2 T): the tracker's, from the sensing period (design choice)."""
    return sigma_accel_mps2**2 * sensing_period_s


# Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]] kron I2 (per axis x, y), split by power of dt, flattened
_Q_TERMS = np.stack(
    [
        np.kron(b, np.eye(2)).ravel()
        for b in ([[1 / 3, 0], [0, 0]], [[0, 1 / 2], [1 / 2, 0]], [[0, 0], [0, 1]])
    ]
)


def predict(
    x: np.ndarray, P: np.ndarray, dt_s: np.ndarray | float, q_m2ps3: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """Prior of x (N,4), P (N,4,4) after dt_s (scalar or (N,)), CWNA noise q (Bar-Shalom et al. 6.2.2)."""
    dt = np.asarray(dt_s, dtype=float).reshape(-1, 1)  # (1, 1) for a scalar: broadcast, not copied
    q = np.asarray(q_m2ps3, dtype=float).reshape(-1, 1)
    x_prior = x.copy()
    x_prior[:, :2] += dt * x[:, 2:]
    P_prior = P.copy()  # F P F^T with F = [[I, dt I], [0, I]], by 2x2 blocks
    P_prior[:, :2] += dt[:, :, None] * P_prior[:, 2:]
    P_prior[:, :, :2] += dt[:, :, None] * P_prior[:, :, 2:]
    P_prior += (q * np.concatenate((dt**3, dt**2, dt), axis=1) @ _Q_TERMS).reshape(-1, 4, 4)
    return x_prior, P_prior


def transposed(A: np.ndarray) -> np.ndarray:
    """Transposes of stacked matrices, contiguous (matmul on a transposed view is several times slower)."""
    return np.ascontiguousarray(A.transpose(0, 2, 1))


def update(
    x: np.ndarray, P: np.ndarray, z: np.ndarray, R: np.ndarray, sensor_xy_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Posterior of the measured subset x[rows] (k,4), P[rows] (k,4,4); the caller writes it back.
    K = P H^T (H P H^T + R)^-1 with H = [Hxy, 0], x + K (z - h), (I - K H) P symmetrised; compiled
    (desim.perception.ekf_core.update, one pass over the tracks)."""
    as_float = (np.ascontiguousarray(a, dtype=float) for a in (x, P, z, R, sensor_xy_m))
    return ekf_core.update(*as_float)


def update_velocity(
    x: np.ndarray, P: np.ndarray, v_mps: np.ndarray, R_v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Linear Kalman update of x (k,4), P (k,4,4) with a measured velocity v_mps (k,2), covariance R_v.

    H = [0 I]: a connected vehicle's own speed and heading from its BSM (thesis 4.1: BSMs "correct
    and associate particular clusters"). Position moves too, through the position-velocity covariance.
    """
    PHt = P[:, :, 2:]  # P H^T
    K = PHt @ inv2(P[:, 2:, 2:] + R_v)
    P_post = P - K @ transposed(PHt)
    return x + np.einsum("kij,kj->ki", K, v_mps - x[:, 2:]), 0.5 * (P_post + transposed(P_post))
