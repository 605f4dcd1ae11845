"""An application's handle on the run (the `ctx` of every hook): what it may read, send and command.

Reading: the clock, its own random stream ("app.<name>", desim.kernel.rng), the fleet with roles, each
vehicle's state, and what an AV perceives (its confirmed tracks plus the fused objects it accepted).
Acting: sending a message of its own class through the run's radio, commanding a vehicle through SUMO
(desim.sumo.bridge: speed, slow down, lane change, stop, release), and writing rows to its own tables.
An AV under desim's control loop (control.enabled) gets its speed from that loop at every sensing frame,
which overrides an application's speed commands: command AVs only with control off.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from desim.apps.radio_port import AppRadio
from desim.kernel.env import Priority
from desim.recorder import Recorder, Table
from desim.roles import Role

STOP_DURATION_S = 3.0
"""stop(): default time to slow to a stand-still (3 s from 30 m/s is 10 m/s^2, an emergency stop)."""


@dataclass(frozen=True, slots=True)
class VehicleState:
    """One vehicle at the last SUMO step (centre position in the network frame, heading from +x CCW)."""

    vehicle_id: str
    role: Role
    bad_sensor: bool
    x_m: float
    y_m: float
    heading_rad: float
    speed_mps: float
    accel_mps2: float
    lane_id: str
    lane_pos_m: float
    """Front bumper's distance from the lane start, m."""
    length_m: float


@dataclass(frozen=True, slots=True)
class PerceivedWorld:
    """What one AV perceives now: (n, 2) positions and velocities, network frame, predicted to now."""

    xy_m: np.ndarray
    vel_mps: np.ndarray
    from_fusion: np.ndarray
    """(n,) bool: taken from the fused map (a detected false negative of its own sensor)."""


Perceive = Callable[[str, float], PerceivedWorld]


class AppContext:
    """The hooks' `ctx`; built by desim.apps.host for one application."""

    def __init__(self, *, name: str, kernel, world, bridge, recorder: Recorder, radio: AppRadio, perceive):
        """`perceive(av_id, now_s)`: the AV's PerceivedWorld (desim.apps.host builds it on control's
        perception and fusion's corrections)."""
        self.name, self._kernel, self._world, self._bridge = name, kernel, world, bridge
        self._recorder, self._radio, self._perceive = recorder, radio, perceive
        self.rng: np.random.Generator = kernel.rng.stream(f"app.{name}")
        """The application's own random stream (same seed -> same draws, whatever other parts draw)."""

    @property
    def now_s(self) -> float:
        """Run time, s."""
        return float(self._kernel.now)

    def vehicles(self, *roles: Role) -> list[str]:
        """Ids of the vehicles in the network now, of the given roles (none given: all)."""
        w = self._world
        if not roles:
            return list(w.ids)
        return [w.ids[r] for r in np.flatnonzero(w.rows_with_role(*roles))]

    def role(self, vehicle_id: str) -> Role:
        """A vehicle's role (KeyError if it is not in the network)."""
        return Role(int(self._world.role[self._world.index[vehicle_id]]))

    def state(self, vehicle_id: str) -> VehicleState | None:
        """A vehicle's state at the last SUMO step; None if it is not in the network."""
        w = self._world
        row = w.index.get(vehicle_id)
        if row is None:
            return None
        return VehicleState(
            vehicle_id,
            Role(int(w.role[row])),
            bool(w.bad_sensor[row]),
            float(w.x_m[row]),
            float(w.y_m[row]),
            float(w.heading_rad[row]),
            float(w.speed_mps[row]),
            float(w.accel_mps2[row]),
            w.lane_id[row],
            float(w.lane_pos_m[row]),
            float(w.length_m[row]),
        )

    def states(self) -> dict[str, np.ndarray | list]:
        """Every vehicle's state as arrays (n,) aligned with "vehicle_id" (for array code over the fleet)."""
        w = self._world
        return {
            "vehicle_id": list(w.ids),
            "role": w.role.copy(),
            "x_m": w.x_m.copy(),
            "y_m": w.y_m.copy(),
            "heading_rad": w.heading_rad.copy(),
            "speed_mps": w.speed_mps.copy(),
            "accel_mps2": w.accel_mps2.copy(),
            "lane_id": list(w.lane_id),
        }

    def perceived(self, av_id: str) -> PerceivedWorld:
        """What AV av_id perceives now (empty without perception)."""
        return self._perceive(av_id, self.now_s)

    def send(self, cls: str, sender_id: str, payload: bytes, size_bytes: int | None = None) -> bool:
        """Send a message of the application's class `cls` from sender_id now (padded to size_bytes);
        False if not sent (radio off, sender not connected or gone, no SCH radio for an SCH class, over
        the class's max_rate_hz)."""
        return self._radio.send(cls, sender_id, payload, self.now_s, size_bytes)

    def set_speed(self, vehicle_id: str, speed_mps: float) -> None:
        """Hold a vehicle at speed_mps (SUMO still limits the acceleration) until release()."""
        self._bridge.set_speeds([vehicle_id], np.array([float(speed_mps)]))

    def slow_down(self, vehicle_id: str, speed_mps: float, duration_s: float) -> None:
        """Brake (or speed up) linearly to speed_mps over duration_s; SUMO's car following resumes after."""
        self._bridge.slow_down(vehicle_id, float(speed_mps), float(duration_s))

    def stop(self, vehicle_id: str, duration_s: float = STOP_DURATION_S) -> None:
        """Brake to a stand-still over duration_s and stay stopped until release()."""
        self._bridge.slow_down(vehicle_id, 0.0, float(duration_s))
        hold = self._kernel.at(self._kernel.now + float(duration_s), Priority.NORMAL, f"app.{self.name}.stop")
        hold.callbacks.append(lambda _e: self._hold(vehicle_id))

    def _hold(self, vehicle_id: str) -> None:
        if vehicle_id in self._world.index:
            self._bridge.set_speeds([vehicle_id], np.array([0.0]))

    def release(self, vehicle_id: str) -> None:
        """Hand the vehicle's speed back to SUMO's car following."""
        self._bridge.release_speed(vehicle_id)

    def change_lane(self, vehicle_id: str, lane_index: int, duration_s: float = 3.0) -> None:
        """Ask for lane lane_index (0: rightmost) of the current edge, kept for duration_s."""
        self._bridge.change_lane(vehicle_id, lane_index, duration_s)

    def table(self, name: str, schema: dict[str, pa.DataType]) -> Table:
        """The application's table "<app name>_<name>" (written to <name>.parquet in the run folder)."""
        return self._recorder.table(f"{self.name}_{name}", schema)


def no_perception(_av_id: str, _now_s: float) -> PerceivedWorld:
    """PerceivedWorld of a run without perception (or of a vehicle that is not an AV): nothing."""
    return PerceivedWorld(np.empty((0, 2)), np.empty((0, 2)), np.empty(0, dtype=bool))
