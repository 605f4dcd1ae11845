"""World: struct-of-arrays state of every vehicle in the network at the last SUMO step.

Conventions: positions are the vehicle's centre in SUMO network coordinates (m); SUMO
reports the front bumper, the World moves it back by half the length. `heading_rad` is
counter-clockwise from +x (east), converted from SUMO's angle (degrees clockwise from north).
Rows follow SUMO's subscription order and change only when vehicles depart or arrive;
per-vehicle attributes that do not change (length, role, phases...) are static columns.
"""

from dataclasses import dataclass

import numpy as np

from desim.geometry import Motion, as_xy, heading_from_sumo_angle
from desim.roles import Role


@dataclass
class VehicleStates:
    """Dynamic state of all vehicles at one SUMO step, as SUMO reports it."""

    t_s: float
    ids: list[str]
    front_xy_m: np.ndarray  # (n, 2) front-bumper position
    angle_deg: np.ndarray  # SUMO angle, clockwise from north
    speed_mps: np.ndarray
    accel_mps2: np.ndarray
    lane_index: np.ndarray
    lane_id: list[str]
    lane_pos_m: np.ndarray  # distance of the front bumper from the lane start
    leaders: tuple[list[str], np.ndarray] | None = None
    """With SumoBridge(leader_range_m=...): each vehicle's leader ("" for none) and SUMO's gap to it (m,
    from the front bumper plus minGap to the leader's back; -1 for none)."""


class World:
    """All vehicles as arrays; see the module docstring for conventions."""

    def __init__(self):
        self.t_s = 0.0
        self.ids: list[str] = []
        self.index: dict[str, int] = {}
        self.speed_mps = self.accel_mps2 = np.empty(0)
        self._angle_deg, self._front_xy_m = np.empty(0), np.empty((0, 2))
        self._geometry: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._motion_all: Motion | None = None
        self.lane_index = np.empty(0, dtype=np.int16)
        self.lane_id: list[str] = []
        self.lane_pos_m = np.empty(0)
        self.version = 0
        """Incremented whenever rows change (a departure or arrival): row-indexed caches check it."""
        self._half_length_m = np.empty(0)
        self._defaults: dict[str, tuple[type, object]] = {}
        self._records: dict[str, dict[str, object]] = {}
        self._static: dict[str, np.ndarray] = {}
        for name, dtype, default in (
            ("length_m", np.float64, 0.0),
            ("width_m", np.float64, 0.0),
            ("type_id", object, ""),
            ("role", np.int8, int(Role.LEGACY)),
            ("bad_sensor", np.bool_, False),
        ):
            self.add_static_column(name, dtype, default)

    @property
    def n(self) -> int:
        return len(self.ids)

    def add_static_column(self, name: str, dtype: type, default: object) -> None:
        """Register a per-vehicle attribute set at departure (e.g. a schedule's phase); idempotent."""
        if name in self._defaults:
            return
        self._defaults[name] = (dtype, default)
        self._static[name] = np.full(self.n, default, dtype=dtype)

    def column(self, name: str) -> np.ndarray:
        """A static column, one value per current row."""
        return self._static[name]

    length_m = property(lambda self: self._static["length_m"], doc="(n,) vehicle length (SUMO vType)")
    width_m = property(lambda self: self._static["width_m"], doc="(n,) vehicle width (SUMO vType)")
    type_id = property(lambda self: self._static["type_id"], doc="(n,) SUMO vType id")
    role = property(lambda self: self._static["role"], doc="(n,) int8 Role")
    bad_sensor = property(lambda self: self._static["bad_sensor"], doc="(n,) bool: an AV with a bad sensor")

    def depart(self, vehicle_id: str, **static: object) -> None:
        """Register a departing vehicle's static attributes (before the next `update`)."""
        unknown = set(static) - set(self._defaults)
        if unknown:
            raise KeyError(f"unknown static column(s) {sorted(unknown)}")
        self._records[vehicle_id] = static

    def retire(self, vehicle_id: str) -> None:
        """Forget an arrived vehicle (its row disappears at the next `update`)."""
        self._records.pop(vehicle_id, None)

    def update(self, states: VehicleStates) -> None:
        """Take a SUMO step's states; rebuild rows and static columns if the vehicle set changed."""
        self.t_s = states.t_s
        if states.ids != self.ids:
            self._rebuild_rows(states.ids)
        self._angle_deg, self._front_xy_m, self._geometry = states.angle_deg, states.front_xy_m, None
        self._motion_all = None
        self.speed_mps = states.speed_mps
        self.accel_mps2 = states.accel_mps2
        self.lane_index = states.lane_index
        self.lane_id = states.lane_id
        self.lane_pos_m = states.lane_pos_m

    def _centre_and_heading(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_m, y_m, heading_rad), computed on first use after each update."""
        if self._geometry is None:
            heading = heading_from_sumo_angle(self._angle_deg)
            x_m = self._front_xy_m[:, 0] - self._half_length_m * np.cos(heading)
            y_m = self._front_xy_m[:, 1] - self._half_length_m * np.sin(heading)
            self._geometry = (x_m, y_m, heading)
        return self._geometry

    @property
    def x_m(self) -> np.ndarray:
        return self._centre_and_heading()[0]

    @property
    def y_m(self) -> np.ndarray:
        return self._centre_and_heading()[1]

    @property
    def heading_rad(self) -> np.ndarray:
        return self._centre_and_heading()[2]

    def _rebuild_rows(self, ids: list[str]) -> None:
        self.version += 1
        self.ids = list(ids)
        self.index = {vid: row for row, vid in enumerate(self.ids)}
        for name, (dtype, default) in self._defaults.items():
            self._static[name] = np.array(
                [self._records.get(vid, {}).get(name, default) for vid in self.ids], dtype=dtype
            ).reshape(len(self.ids))
        self._half_length_m = 0.5 * self.length_m

    def position_at(self, t_s: float, rows: np.ndarray | None = None) -> np.ndarray:
        """Centre positions (n, 2) extrapolated from the last step at constant acceleration.

        A decelerating vehicle stops rather than reversing (DESIGN step 4: positions between steps).
        """
        return as_xy(self.motion(rows).at(t_s))

    def motion(self, rows: np.ndarray | None = None) -> Motion:
        """Motion of the given rows (default: all, kept until the next step) from the last step
        (desim.geometry.Motion)."""
        if rows is None and self._motion_all is not None:
            return self._motion_all
        sel = slice(None) if rows is None else rows
        z = self.x_m[sel] + 1j * self.y_m[sel]
        motion = Motion(self.t_s, z, self.speed_mps[sel], self.accel_mps2[sel], self.heading_rad[sel])
        if rows is None:
            self._motion_all = motion
        return motion

    def rows_with_role(self, *roles: Role) -> np.ndarray:
        """Boolean mask of rows whose role is one of `roles`."""
        mask = self.role == int(roles[0])
        for role in roles[1:]:
            mask |= self.role == int(role)
        return mask
