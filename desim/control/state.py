"""What control keeps about each AV between frames, and the AVs it drives at one frame."""

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np


class TypeParams(NamedTuple):
    """An AV's car-following parameters as SUMO holds them for its vehicle type (SumoBridge.driver_params)."""

    accel_mps2: float
    decel_mps2: float
    tau_s: float
    min_gap_m: float
    max_speed_mps: float
    speed_factor: float
    emergency_decel_mps2: float


@dataclass
class AvState:
    """Control state of one AV, from its departure to its arrival."""

    params: TypeParams
    depart_s: float
    stop_runner: bool
    """Drawn at departure: it drives through stop signs without stopping."""
    active: bool = False
    """Under control (after the takeover delay); before, SUMO drives it."""
    lane_id: str = ""
    best_lanes: dict[int, tuple[int, float]] = field(default_factory=dict)
    """SUMO's best lanes on its edge: lane index -> (lanes to change for the route, drivable metres)."""
    stop_phase: str = ""
    """Empty (no stop ahead), "approach" (a stop line ahead), "hold" (stopped, waiting) or "released"."""
    longitudinal: str = "free"
    """The last longitudinal state: "free", "follow", "slow_fn" or "yield"."""
    lateral: str = ""
    """The last lane change refused: "lane_change_wait", "lane_change_abort", or "" for none."""
    lc_until_s: float = -np.inf
    """No new lateral decision before this time (the last lane change is under way)."""


class Step(NamedTuple):
    """The AVs under control at one LIDAR frame, in the order of index i of every (k,) array."""

    now_s: float
    rows: np.ndarray
    """(k,) int, their World rows."""
    ids: tuple[str, ...]
    states: tuple[AvState, ...]
    lane_ids: tuple[str, ...]
    lane_pos_m: np.ndarray
    """(k,) front bumper from the lane's start."""
    v_mps: np.ndarray
    """(k,) speed."""
    xy_m: np.ndarray
    """(k, 2) centre, network coordinates."""
    heading_rad: np.ndarray
    """(k,) counter-clockwise from east."""
