"""The devices listening on one DSRC channel over the current World step, and who may hear a sender.

Cached by the medium per World step: their device indices, their motion over the step (positions
between steps are extrapolated, desim.geometry.Motion) and, with many listeners, their order along x
at the step's start, so a frame's candidate receivers are searched in the strip of x within range of
the sender instead of among everyone (no N^2 work per step in dense traffic).
"""

import numpy as np

from desim.net.devices import ALTERNATING, DeviceTable

INDEXED_LISTENERS = 4000
"""From this many listeners on a channel, candidates come from the x-strip (Listeners.near), below it
from one pass over all, which is cheaper there (both give the same candidates). Measured 2026-12-17,
straight road at 0.1 veh/m, CPU per frame, one pass / strip: 400 listeners 17 / 38 us, 2,000 33 / 43
us, 5,000 60 / 46 us (the strip costs with its ~340 candidates, the pass with all listeners)."""


class Listeners:
    """The devices with a radio for one channel and their motion over the current World step."""

    __slots__ = (
        "key",
        "index",
        "slot",
        "motion",
        "half_a",
        "rows",
        "any_alternating",
        "_order",
        "_x0_m",
        "_reach",
    )

    def __init__(self, key: tuple, devices: DeviceTable, index: np.ndarray):
        self.key, self.index = key, index
        self.slot = dict(zip(index.tolist(), range(len(index)), strict=True))
        """device index -> position in `index`."""
        self.motion = devices.motion(index)
        self.half_a = np.zeros(len(index), complex) if self.motion.half_a is None else self.motion.half_a
        """The motion's half acceleration (zeros when every listener keeps its speed)."""
        self.rows = np.arange(len(index))
        self.any_alternating = bool((devices.access[index] == ALTERNATING).any())
        self._order: np.ndarray | None = None
        """Positions in `index` by x at the step's start (ascending)."""
        self._x0_m = np.zeros(0)
        """x at the step's start in that order."""
        self._reach: tuple[float, float] = (0.0, 0.0)

    def near(self, z_m: complex, range_m: float, t_s: float) -> np.ndarray:
        """Positions in `index` (ascending) of every listener that may be within range_m of z_m at t_s:
        those whose x at the step's start is within range_m of z_m's, widened by twice the farthest any
        listener can have moved since (a superset; the medium keeps those truly within range_m)."""
        motion = self.motion
        if self._order is None:
            self._order = np.argsort(motion.z0_m.real, kind="stable")
            self._x0_m = motion.z0_m.real[self._order]
            half_a = 0.0 if motion.half_a is None else float(np.abs(motion.half_a).max())
            self._reach = float(np.abs(motion.v).max()), half_a
        dt_s = max(t_s - motion.t0_s, 0.0)
        speed_mps, half_a = self._reach
        moved_m = speed_mps * dt_s + half_a * dt_s * dt_s
        radius_m = (range_m + 2.0 * moved_m) * (1.0 + 1e-9) + 1e-6  # float rounding
        lo = self._x0_m.searchsorted(z_m.real - radius_m, side="left")
        hi = self._x0_m.searchsorted(z_m.real + radius_m, side="right")
        return np.sort(self._order[lo:hi])
