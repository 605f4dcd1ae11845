"""The devices listening on one DSRC channel over the current World step, and who may hear a sender.

Cached by the medium per World step: their device indices, their motion over the step (positions
between steps are extrapolated, desim.geometry.Motion) and, with many listeners, a k-d tree of their
positions at the step's start, so a frame's candidate receivers come without a pass over everyone
(no N^2 work per step in dense traffic).
"""

import numpy as np
from scipy.spatial import cKDTree

from desim.geometry import as_xy
from desim.net.devices import ALTERNATING, DeviceTable

INDEXED_LISTENERS = 400
"""From this many listeners on a channel, candidates come from a spatial index (Listeners.near), below
it from one pass over all (cheaper for few; both give the same candidates; our choice, measured)."""


class Listeners:
    """The devices with a radio for one channel and their motion over the current World step."""

    __slots__ = ("key", "index", "slot", "motion", "any_alternating", "_tree", "_reach")

    def __init__(self, key: tuple, devices: DeviceTable, index: np.ndarray):
        self.key, self.index = key, index
        self.slot = dict(zip(index.tolist(), range(len(index)), strict=True))
        """device index -> position in `index`."""
        self.motion = devices.motion(index)
        self.any_alternating = bool((devices.access[index] == ALTERNATING).any())
        self._tree: cKDTree | None = None
        self._reach: tuple[float, float] = (0.0, 0.0)

    def near(self, z_m: complex, range_m: float, t_s: float) -> np.ndarray:
        """Positions in `index` (ascending) of every listener that may be within range_m of z_m at t_s: a
        k-d tree of the positions at the step's start, searched in range_m widened by twice the farthest
        any listener can have moved since (a superset; the medium keeps those truly within range_m)."""
        motion = self.motion
        if self._tree is None:
            self._tree = cKDTree(as_xy(motion.z0_m))
            half_a = 0.0 if motion.half_a is None else float(np.abs(motion.half_a).max())
            self._reach = float(np.abs(motion.v).max()), half_a
        dt_s = max(t_s - motion.t0_s, 0.0)
        speed_mps, half_a = self._reach
        moved_m = speed_mps * dt_s + half_a * dt_s * dt_s
        radius_m = (range_m + 2.0 * moved_m) * (1.0 + 1e-9) + 1e-6  # float rounding
        hits = self._tree.query_ball_point((z_m.real, z_m.imag), radius_m, return_sorted=True)
        return np.array(hits, dtype=np.int64)
