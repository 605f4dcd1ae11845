"""Frames: rigid transforms of received points into the local frame (thesis §3.2.3), age compensation
and projection of 2-D estimates onto range, the state the thesis tests (§3.2.2).

A pose is (x_m, y_m, heading_rad) of a frame's origin in the network frame, heading counter-clockwise
from east (as `desim.messages.Superframe.ref_heading_rad`). A point p given in that frame lies at
R(heading) p + (x_m, y_m) in the network frame; pose (0, 0, 0) is the network frame itself.
"""

import numpy as np

from desim.fusion import gaussian_core


def _rotation(angle_rad: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 2, 2) by `angle_rad` counter-clockwise (thesis §3.2.3 rotation transform)."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.stack((np.stack((c, -s), axis=-1), np.stack((s, c), axis=-1)), axis=-2)


def _relative(from_pose, to_pose) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (..., 2, 2) and offset (..., 2) taking `from_pose` coordinates into `to_pose` coordinates."""
    f, t = np.asarray(from_pose, dtype=float), np.asarray(to_pose, dtype=float)
    r_to = _rotation(-t[..., 2])
    offset_m = np.einsum("...ij,...j->...i", r_to, f[..., :2] - t[..., :2])
    return _rotation(f[..., 2] - t[..., 2]), offset_m


def to_local(points_xy, cov, from_pose, to_pose) -> tuple[np.ndarray, np.ndarray]:
    """Points (n, 2) and covariances (n, 2, 2) from the `from_pose` frame into the `to_pose` frame.

    Translation then rotation by the relative heading (thesis §3.2.3): x' = R p + offset, P' = R P R^T.
    Poses are (3,) or per point (n, 3).
    """
    xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    p = np.asarray(cov, dtype=float).reshape(-1, 2, 2)
    r, offset_m = _relative(from_pose, to_pose)
    return np.einsum("...ij,...j->...i", r, xy) + offset_m, r @ p @ np.swapaxes(r, -1, -2)


def vectors_to_local(vectors_xy, from_pose, to_pose) -> np.ndarray:
    """Free vectors (n, 2) such as velocities: rotated by the relative heading only (thesis §3.2.3)."""
    r, _ = _relative(from_pose, to_pose)
    return np.einsum("...ij,...j->...i", r, np.asarray(vectors_xy, dtype=float).reshape(-1, 2))


def predict_to(xy, vel, cov, vel_cov, pos_vel_cov, age_s, q_m2ps3: float) -> tuple[np.ndarray, np.ndarray]:
    """Constant-velocity prediction of estimates (n, 2) over `age_s`: mean + v dt, covariance the position
    block of F P F^T + Q with F = [[I, dt I], [0, I]]: Pp + dt (Ppv + Ppv^T) + dt^2 Pv + q dt^3 / 3 per axis.

    `cov`, `vel_cov`, `pos_vel_cov`: (n, 2, 2) position, velocity and position-velocity covariances (as a
    superframe carries them); q dt^3 / 3 is the position block of the continuous white-noise-acceleration
    process noise of power spectral density `q_m2ps3` (Bar-Shalom, Li & Kirubarajan 2001, 6.2.2). Ages are
    scalar or (n,), never negative.
    """
    dt_s = np.asarray(age_s, dtype=float)
    if (dt_s < 0).any():
        raise ValueError("age_s must be >= 0 (prediction runs forward in time)")
    xy = np.ascontiguousarray(xy, dtype=float).reshape(-1, 2)
    n = len(xy)
    dt = (
        dt_s
        if dt_s.shape == (n,) and dt_s.flags.c_contiguous
        else np.ascontiguousarray(np.broadcast_to(dt_s, (n,)))
    )
    vel, cov, vel_cov, pos_vel_cov = (
        _rows(a, shape)
        for a, shape in ((vel, (n, 2)), (cov, (n, 2, 2)), (vel_cov, (n, 2, 2)), (pos_vel_cov, (n, 2, 2)))
    )
    return gaussian_core.predicted(xy, vel, cov, vel_cov, pos_vel_cov, dt, dt**3, float(q_m2ps3))


def _rows(a, shape: tuple[int, ...]) -> np.ndarray:
    """`a` as a C-contiguous float array of `shape` (a row per estimate): as given if it is one, else its
    rows broadcast over the estimates, as numpy would (received objects' arrays pass as they are)."""
    if type(a) is np.ndarray and a.shape == shape and a.dtype == np.float64 and a.flags.c_contiguous:
        return a
    a = np.asarray(a, dtype=float).reshape(-1, *shape[1:])
    return np.ascontiguousarray(np.broadcast_to(a, shape))


def to_range(xy, cov, sensor_xy=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Range (n,) from the sensor (one point) and its variance u^T P u, u the unit line of sight (first
    order, §3.2.2).

    At zero range the line of sight is undefined and the variance is the mean of the two axes'.
    """
    sensor_x, sensor_y = (float(v) for v in np.asarray(sensor_xy, dtype=float).reshape(2))
    return gaussian_core.to_range(
        np.ascontiguousarray(xy, dtype=float).reshape(-1, 2),
        np.ascontiguousarray(cov, dtype=float).reshape(-1, 2, 2),
        sensor_x,
        sensor_y,
    )
