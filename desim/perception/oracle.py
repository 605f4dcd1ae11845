"""Oracle object lists: the vehicles truly within sensor range, with Gaussian position error.

What superframes carry when perception is off (perception.enabled = false): object lists whose size
follows traffic, for radio studies without the cost of LIDAR and tracking. Range: the LIDAR's;
position sigma of a good sensor perception.oracle_sigma_m, a bad one's sqrt(bad_variance_factor) times
it (variance 4x, thesis 4.2).
"""

import hashlib

import numpy as np

from desim.messages import Superframe
from desim.perception.objects import superframe_of


def object_id(vehicle_id: str) -> int:
    """16-bit object id of a vehicle (blake2b), stable across senders."""
    return int.from_bytes(hashlib.blake2b(vehicle_id.encode(), digest_size=2).digest(), "little")


class OracleObjects:
    """Builds the superframe of one AV from the World."""

    def __init__(
        self, world, rng: np.random.Generator, *, range_m: float, sigma_m: float, bad_variance_factor: float
    ):
        self.world, self.rng, self.range_m, self.sigma_m = world, rng, range_m, sigma_m
        self.bad_sigma_factor = float(np.sqrt(bad_variance_factor))

    def superframe(self, row: int, t_s: float) -> Superframe:
        w = self.world
        dx, dy = w.x_m - w.x_m[row], w.y_m - w.y_m[row]
        near = np.flatnonzero((np.hypot(dx, dy) <= self.range_m) & (np.arange(w.n) != row))
        sigma_m = self.sigma_m * (self.bad_sigma_factor if w.bad_sensor[row] else 1.0)
        xy = np.column_stack((w.x_m[near], w.y_m[near])) + self.rng.normal(0.0, sigma_m, (len(near), 2))
        vel = np.column_stack(
            (w.speed_mps[near] * np.cos(w.heading_rad[near]), w.speed_mps[near] * np.sin(w.heading_rad[near]))
        )
        cov = np.zeros((len(near), 2, 2))
        cov[:, 0, 0] = cov[:, 1, 1] = sigma_m**2
        ids = [object_id(w.ids[i]) for i in near]
        exact = np.zeros((len(near), 2, 2))  # the true velocity, independent of the position error
        return superframe_of(
            w,
            row,
            t_s,
            object_ids=ids,
            xy_m=xy,
            vel_mps=vel,
            cov_m2=cov,
            vel_cov_m2ps2=exact,
            pos_vel_cov_m2ps=exact,
            age_s=np.zeros(len(near)),
        )
