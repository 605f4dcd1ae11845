"""Batched EKF against a loop of filterpy ExtendedKalmanFilter objects: predict + update per step.

Both run the same tracks, measurements and noise in this process (1,000 tracks, 10 Hz, every track
measured every step, range-bearing from a moving sensor); repetitions alternate so drift on the
machine affects both, and the final states are compared. Target: ratio >= 50.

    .venv/bin/python benchmarks/ekf_batch.py [--tracks 1000] [--steps 50] [--repeats 3]
"""

import argparse
import json
import statistics
import time

import numpy as np
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import ExtendedKalmanFilter

from desim.geometry import wrap_rad
from desim.perception import ekf

DT_S = 0.1  # thesis 4.1: sensors at 10 Hz
Q_M2PS3 = ekf.process_noise_q_m2ps3(DT_S)


def hx(x, sensor_xy):
    """filterpy Hx: [range, bearing] of the state from the sensor."""
    dx, dy = x[0] - sensor_xy[0], x[1] - sensor_xy[1]
    return np.array([np.hypot(dx, dy), np.arctan2(dy, dx)])


def h_jacobian(x, sensor_xy):
    """filterpy HJacobian of hx."""
    dx, dy = x[0] - sensor_xy[0], x[1] - sensor_xy[1]
    r2 = dx * dx + dy * dy
    r = np.sqrt(r2)
    return np.array([[dx / r, dy / r, 0.0, 0.0], [-dy / r2, dx / r2, 0.0, 0.0]])


def residual(a, b):
    """filterpy residual with the bearing wrapped."""
    y = a - b
    y[1] = wrap_rad(y[1])
    return y


def scenario(n_tracks: int, steps: int, seed: int = 0):
    """Initial x (N,4), P (N,4,4) and per step z (N,2), R (N,2,2), sensor_xy (N,2)."""
    rng = np.random.default_rng(seed)
    truth = np.column_stack((rng.uniform(-100, 100, (n_tracks, 2)), rng.uniform(-15, 15, (n_tracks, 2))))
    sensor = truth[:, :2] + rng.uniform(-60, 60, (n_tracks, 2))
    x0 = truth + rng.normal(0, [1.0, 1.0, 3.0, 3.0], (n_tracks, 4))
    P0 = np.broadcast_to(np.diag([1.0, 1.0, 9.0, 9.0]), (n_tracks, 4, 4)).copy()
    R = np.broadcast_to(np.diag([0.3**2, 0.005**2]), (n_tracks, 2, 2)).copy()
    scans = []
    for _ in range(steps):
        truth[:, :2] += DT_S * truth[:, 2:]
        sensor += DT_S * np.array([10.0, 0.0])
        d = truth[:, :2] - sensor
        z = np.column_stack((np.hypot(d[:, 0], d[:, 1]), np.arctan2(d[:, 1], d[:, 0])))
        z = z + rng.normal(0, [0.3, 0.005], z.shape)
        z[:, 1] = wrap_rad(z[:, 1])
        scans.append((z, R, sensor.copy()))
    return x0, P0, scans


def batched_s(x, P, scans) -> tuple[float, np.ndarray]:
    """Seconds per step of ekf.predict + ekf.update on all tracks at once, and the final states."""
    start = time.perf_counter()
    for z, R, sensor_xy in scans:
        x, P = ekf.predict(x, P, DT_S, Q_M2PS3)
        x, P = ekf.update(x, P, z, R, sensor_xy)
    return (time.perf_counter() - start) / len(scans), x


def filterpy_loop_s(x, P, scans) -> tuple[float, np.ndarray]:
    """Seconds per step of predict + update on one filterpy ExtendedKalmanFilter per track."""
    filters = []
    for i in range(len(x)):
        f = ExtendedKalmanFilter(dim_x=4, dim_z=2)
        f.x, f.P = x[i].copy(), P[i].copy()
        f.F = np.eye(4) + np.eye(4, k=2) * DT_S
        f.Q = Q_continuous_white_noise(2, DT_S, Q_M2PS3, block_size=2, order_by_dim=False)
        filters.append(f)
    start = time.perf_counter()
    for z, R, sensor_xy in scans:
        for i, f in enumerate(filters):
            f.predict()
            f.update(
                z[i], h_jacobian, hx, R=R[i], args=(sensor_xy[i],), hx_args=(sensor_xy[i],), residual=residual
            )
    elapsed = time.perf_counter() - start
    return elapsed / len(scans), np.array([f.x for f in filters])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tracks", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    x0, P0, scans = scenario(args.tracks, args.steps)
    batched, loop = [], []
    for _ in range(args.repeats):
        t_batch, x_batch = batched_s(x0, P0, scans)
        t_loop, x_loop = filterpy_loop_s(x0, P0, scans)
        batched.append(t_batch)
        loop.append(t_loop)
    batched_ms, loop_ms = 1e3 * statistics.median(batched), 1e3 * statistics.median(loop)
    report = {
        "tracks": args.tracks,
        "steps": args.steps,
        "batched_ms_per_step": round(batched_ms, 3),
        "filterpy_loop_ms_per_step": round(loop_ms, 3),
        "ratio": round(loop_ms / batched_ms, 1),
        "max_state_diff": float(np.abs(x_batch - x_loop).max()),
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
