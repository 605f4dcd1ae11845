"""DSRC devices: connected vehicles, AVs and RSUs, with stable indices for the whole run.

A device keeps its index from departure to the end of the run (indices are never reused), so
per-transmission arrays indexed by device stay valid while vehicles come and go. Positions
are taken from the World (extrapolated to the instant asked for) or, for RSUs, fixed.
"""

import numpy as np

from desim.geometry import Motion, as_xy

CONTINUOUS, ALTERNATING = 0, 1


class DeviceTable:
    """Growable per-device arrays: id, RSU flag, SCH radio, 1609.4 access mode, presence."""

    def __init__(self, world):
        self.world = world
        self.ids: list[str] = []
        self.index: dict[str, int] = {}
        self.is_rsu = np.zeros(0, dtype=bool)
        self.has_sch = np.zeros(0, dtype=bool)
        self.access = np.zeros(0, dtype=np.int8)
        self.present = np.zeros(0, dtype=bool)
        self.fixed_xy_m = np.zeros((0, 2))
        self.since_s = np.zeros(0)
        self.present_s = np.zeros(0)
        """Time each device has been present (for channel busy ratios)."""
        self.version = 0
        """Incremented when a device is added or leaves (listener caches check it)."""
        self._rows_version = -1
        self._rows = np.zeros(0, dtype=np.int64)
        self._motion_key: tuple | None = None
        self._motion: Motion | None = None

    @property
    def n(self) -> int:
        return len(self.ids)

    def add(self, device_id: str, t_s: float, has_sch: bool, access: int, xy_m=None) -> int:
        """Register a device (a vehicle at departure, an RSU at the start); returns its index."""
        idx = len(self.ids)
        self.ids.append(device_id)
        self.index[device_id] = idx
        self.is_rsu = np.append(self.is_rsu, xy_m is not None)
        self.has_sch = np.append(self.has_sch, has_sch)
        self.access = np.append(self.access, np.int8(access))
        self.present = np.append(self.present, True)
        self.fixed_xy_m = np.vstack((self.fixed_xy_m, [xy_m if xy_m is not None else (np.nan, np.nan)]))
        self.since_s = np.append(self.since_s, t_s)
        self.present_s = np.append(self.present_s, 0.0)
        self.version += 1
        return idx

    def remove(self, device_id: str, t_s: float) -> None:
        """A vehicle left the network: its device stops sending and receiving."""
        idx = self.index.get(device_id)
        if idx is not None and self.present[idx]:
            self.present[idx] = False
            self.present_s[idx] += t_s - self.since_s[idx]
            self.version += 1

    def presence_s(self, t_s: float) -> np.ndarray:
        """Seconds each device has been present up to t_s."""
        return self.present_s + np.where(self.present, t_s - self.since_s, 0.0)

    def world_rows(self) -> np.ndarray:
        """World row of each device (-1 for RSUs and absent vehicles), cached per World version."""
        if self._rows_version != self.world.version or len(self._rows) != self.n:
            index = self.world.index
            self._rows = np.array([index.get(d, -1) for d in self.ids], dtype=np.int64)
            self._rows_version = self.world.version
        return self._rows

    def motion(self, devices: np.ndarray | None = None) -> "Motion":
        """Motion of the given devices (default: all) over the World's current step (all: cached)."""
        key = (self.world.version, self.world.t_s, self.n)
        if devices is None and self._motion_key == key:
            return self._motion
        w, rows = self.world, self.world_rows()
        if devices is not None:
            rows = rows[devices]
        moving = rows >= 0
        r = rows[moving]
        fixed = self.fixed_xy_m if devices is None else self.fixed_xy_m[devices]
        z = fixed[:, 0] + 1j * fixed[:, 1]
        z[moving] = w.x_m[r] + 1j * w.y_m[r]
        speed, accel, heading = np.zeros((3, len(rows)))
        speed[moving], accel[moving], heading[moving] = w.speed_mps[r], w.accel_mps2[r], w.heading_rad[r]
        motion = Motion(w.t_s, z, speed, accel, heading)
        if devices is None:
            self._motion, self._motion_key = motion, key
        return motion

    def positions_m(self, t_s: float, devices: np.ndarray | None = None) -> np.ndarray:
        """(k, 2) positions of the given devices (default: all) at t_s: vehicles extrapolated from the
        last step at constant acceleration (desim.geometry.Motion), RSUs fixed."""
        return as_xy(self.motion(devices).at(t_s))
