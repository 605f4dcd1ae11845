"""In-process SUMO through libsumo, with subscriptions and one-line errors.

SUMO prints its warnings and errors on the process's stderr and has no option to stay quiet
but keep them, so while SUMO runs file descriptor 2 points at `sumo.log` in the run folder.
When SUMO fails, the first 'Error:' line of that log becomes the SumoError message.
"""

import contextlib
import ctypes
import os
import sys
from dataclasses import dataclass
from itertools import chain
from pathlib import Path
from xml.etree import ElementTree

import libsumo
import numpy as np
from libsumo import constants as tc

from desim.errors import SumoError
from desim.sumo import preflight
from desim.sumo.demand import net_file_of
from desim.world import VehicleStates

POS, ANGLE, SPEED, ACCEL, LANE_INDEX, LANE_ID, LANE_POS = (
    tc.VAR_POSITION,
    tc.VAR_ANGLE,
    tc.VAR_SPEED,
    tc.VAR_ACCELERATION,
    tc.VAR_LANE_INDEX,
    tc.VAR_LANE_ID,
    tc.VAR_LANEPOSITION,
)
VEHICLE_VARS = (POS, ANGLE, SPEED, ACCEL, LANE_INDEX, LANE_ID, LANE_POS)
SIM_VARS = (
    tc.VAR_DEPARTED_VEHICLES_IDS,
    tc.VAR_ARRIVED_VEHICLES_IDS,
    tc.VAR_TIME,
    tc.VAR_MIN_EXPECTED_VEHICLES,
    tc.VAR_COLLIDING_VEHICLES_NUMBER,
)
STOP_RUNNER_SPEED_MODE = 0b100111
"""TraCI speed mode: keep safe speed and accel/decel limits, ignore right of way and stop signs (bit 3 off)
and drive across the junction regardless (bit 5) [sumo.dlr.de/docs/TraCI/Change_Vehicle_State.html]."""
AV_SPEED_MODE = 0b100000
"""TraCI speed mode of a controlled AV: no safe speed, no accel/decel bounds, no right of way, no red-light
braking (bits 0-4 off), foes inside a junction disregarded (bit 5): the commanded speed is applied as it is
[sumo.dlr.de/docs/TraCI/Change_Vehicle_State.html]. desim.control bounds the acceleration itself."""
NO_GEO_REFERENCE = "!"
LIBC = ctypes.CDLL(None)
"""The C library of the process (fflush of SUMO's stdio buffers)."""
AV_LANE_CHANGE_MODE = 0
"""TraCI lane change mode of a controlled AV: no change of SUMO's own (bits 0-7 off); changeLane
requests are executed without regard to other vehicles (bits 8-9 = 0)
[sumo.dlr.de/docs/TraCI/Change_Vehicle_State.html]."""


@dataclass
class Collision:
    """One collision as SUMO reports it (simulation.getCollisions)."""

    t_s: float
    collider: str
    victim: str
    kind: str
    lane: str
    collider_speed_mps: float
    victim_speed_mps: float


@dataclass
class StepData:
    """What one SUMO step changed."""

    states: VehicleStates
    departed: list[str]
    arrived: list[str]
    collisions: list[Collision]


def georeferenced(sumocfg: Path) -> bool:
    """Whether the configuration's network has a projection (its <location projParameter> is not "!")."""
    with preflight.open_input(net_file_of(sumocfg)) as f:
        for _, element in ElementTree.iterparse(f):
            if element.tag == "location":
                return element.get("projParameter", NO_GEO_REFERENCE) != NO_GEO_REFERENCE
    return False


def leaders_of(results: dict) -> tuple[list[str], np.ndarray]:
    """Each vehicle's subscribed leader ("" for none) and the gap from its front plus minGap to the leader's
    back (-1 for none)."""
    pairs = [r.get(tc.VAR_LEADER) or ("", -1.0) for r in results.values()]
    return [leader for leader, _ in pairs], np.fromiter((gap for _, gap in pairs), float, len(pairs))


def sumo_version() -> str:
    """Version string of the SUMO library in use."""
    return libsumo.__version__


class SumoBridge:
    """One SUMO instance (libsumo allows one per process)."""

    def __init__(
        self,
        sumocfg: Path,
        step_length_s: float,
        *,
        seed: int,
        log_path: Path,
        route_files: list[Path] = (),
        collision_action: str = "remove",
        check_junctions: bool = True,
        extra_args: list[str] = (),
        begin_s: float = 0.0,
        end_s: float | None = None,
        leader_range_m: float | None = None,
    ):
        """`begin_s`: SUMO's time at the run's t = 0 (step results are reported in run time, t - begin_s);
        `end_s`: SUMO's --end (the SUMO time of the run's last step; None: no end, SUMO's -1);
        `leader_range_m`: also subscribe each leader within that distance (VehicleStates.leaders)."""
        self.log_path = log_path
        self.leader_range_m = leader_range_m
        self._lane_length_m: dict[str, float] = {}
        self.begin_s, self.end_s = begin_s, end_s
        self.step_length_s = step_length_s
        self.sumocfg, self.route_files = sumocfg, list(route_files)
        options = {
            "-c": str(sumocfg),
            "--step-length": f"{step_length_s:g}",
            "--seed": str(seed),
            "--begin": preflight.seconds_text(begin_s),
            "--no-step-log": "true",
            "--collision.action": collision_action,
            "--collision.check-junctions": "true" if check_junctions else "false",
            "--collision.mingap-factor": "0",  # only physical overlap is a collision
        }
        self.args = [part for item in options.items() for part in item]
        if route_files:
            self.args += ["--route-files", ",".join(str(p) for p in route_files)]
        self.args += list(extra_args)
        self.running = False
        self.expected_vehicles = -1
        """Vehicles in the network or waiting to depart after the last step (0: every vehicle has left)."""
        self._saved_stderr_fd: int | None = None

    def start(self) -> None:
        """Check the inputs (see preflight), then start SUMO; a refused input raises SumoError."""
        preflight.check_xml(preflight.input_files(self.sumocfg, self.route_files))
        preflight.load_once(self.args, end_s=self.begin_s + self.step_length_s)
        self._redirect_stderr()
        end = "-1" if self.end_s is None else preflight.seconds_text(self.end_s)
        try:
            with self._stdout_to_log():
                libsumo.start(["sumo", *self.args, "--end", end])
        except Exception as exc:  # libsumo raises SWIG exceptions with no useful text at start
            self._restore_stderr()
            raise SumoError(self._error_message(exc, "SUMO did not start")) from None
        self.running = True
        libsumo.simulation.subscribe(list(SIM_VARS))

    def step(self) -> StepData:
        """Advance SUMO by one step and return what changed."""
        try:
            libsumo.simulationStep()
            sim = libsumo.simulation.getSubscriptionResults()
            departed = list(sim[tc.VAR_DEPARTED_VEHICLES_IDS])
            for vid in departed:
                libsumo.vehicle.subscribe(vid, list(VEHICLE_VARS))
                if self.leader_range_m is not None:  # added to the vehicle's subscription
                    libsumo.vehicle.subscribeLeader(vid, self.leader_range_m)
            t_s = sim[tc.VAR_TIME] - self.begin_s if self.begin_s else sim[tc.VAR_TIME]
            self.expected_vehicles = sim[tc.VAR_MIN_EXPECTED_VEHICLES]
            collisions = [
                Collision(t_s, c.collider, c.victim, c.type, c.lane, c.colliderSpeed, c.victimSpeed)
                for c in (libsumo.simulation.getCollisions() if sim[tc.VAR_COLLIDING_VEHICLES_NUMBER] else ())
            ]
            results = libsumo.vehicle.getAllSubscriptionResults()
            states = self._states(t_s, results)
            if self.leader_range_m is not None:
                states.leaders = leaders_of(results)
        except (libsumo.TraCIException, libsumo.FatalTraCIError) as exc:
            raise SumoError(self._error_message(exc, "SUMO failed")) from None
        return StepData(states, departed, list(sim[tc.VAR_ARRIVED_VEHICLES_IDS]), collisions)

    @staticmethod
    def _states(t_s: float, results: dict) -> VehicleStates:
        """Subscription results -> arrays, in one pass over the vehicles."""
        records = results.values()
        rows = [(*r[POS], r[ANGLE], r[SPEED], r[ACCEL], r[LANE_INDEX], r[LANE_POS]) for r in records]
        values = np.fromiter(chain.from_iterable(rows), float, 7 * len(rows)).reshape(len(rows), 7)
        return VehicleStates(
            t_s=t_s,
            ids=list(results),
            front_xy_m=values[:, :2],
            angle_deg=values[:, 2],
            speed_mps=values[:, 3],
            accel_mps2=values[:, 4],
            lane_index=values[:, 5].astype(np.int16),
            lane_id=[r[LANE_ID] for r in records],
            lane_pos_m=values[:, 6],
        )

    def junction_foes(self, vehicle_id: str, range_m: float) -> list[tuple]:
        """SUMO's vehicles sharing a junction conflict with this one within range_m ahead (vehicle.
        getJunctionFoes): (foe, ego entry distance, foe entry distance, ego exit, foe exit, ...) per foe."""
        return libsumo.vehicle.getJunctionFoes(vehicle_id, range_m)

    def lane_length_m(self, lane_id: str) -> float:
        """A lane's length (asked of SUMO once per lane)."""
        length = self._lane_length_m.get(lane_id)
        if length is None:
            length = self._lane_length_m[lane_id] = libsumo.lane.getLength(lane_id)
        return length

    def min_gap_m(self, vehicle_id: str) -> float:
        """The gap the vehicle keeps to its leader at a standstill (its vType's minGap)."""
        return libsumo.vehicle.getMinGap(vehicle_id)

    def describe(self, vehicle_id: str) -> dict[str, object]:
        """Static attributes of a vehicle that just departed."""
        return {
            "length_m": libsumo.vehicle.getLength(vehicle_id),
            "width_m": libsumo.vehicle.getWidth(vehicle_id),
            "type_id": libsumo.vehicle.getTypeID(vehicle_id),
        }

    def geo_origin_deg(self) -> tuple[float, float] | None:
        """(lat, lon) of the network's origin if the network has a projection (its <location
        projParameter> is not "!"), else None."""
        if not georeferenced(self.sumocfg):
            return None
        lon_deg, lat_deg = libsumo.simulation.convertGeo(0.0, 0.0)
        return lat_deg, lon_deg

    def run_stop_signs(self, vehicle_id: str) -> None:
        """Make a vehicle ignore right of way and stop signs (thesis 4.2.2: some vehicles run the stop)."""
        libsumo.vehicle.setSpeedMode(vehicle_id, STOP_RUNNER_SPEED_MODE)

    def take_over(self, vehicle_id: str) -> None:
        """Hand a vehicle's speed and lane choice to desim: SUMO's own safety checks and lane changes off."""
        libsumo.vehicle.setSpeedMode(vehicle_id, AV_SPEED_MODE)
        libsumo.vehicle.setLaneChangeMode(vehicle_id, AV_LANE_CHANGE_MODE)

    def driver_params(self, vehicle_id: str) -> dict[str, float]:
        """The vehicle's car-following parameters as SUMO holds them (from its vehicle type)."""
        v = libsumo.vehicle
        return {
            "accel_mps2": v.getAccel(vehicle_id),
            "decel_mps2": v.getDecel(vehicle_id),
            "emergency_decel_mps2": v.getEmergencyDecel(vehicle_id),
            "tau_s": v.getTau(vehicle_id),
            "min_gap_m": v.getMinGap(vehicle_id),
            "max_speed_mps": v.getMaxSpeed(vehicle_id),
            "speed_factor": v.getSpeedFactor(vehicle_id),
        }

    def set_speeds(self, vehicle_ids: list[str], speeds_mps: np.ndarray) -> None:
        """Command each vehicle's speed (held until the next command)."""
        set_speed = libsumo.vehicle.setSpeed
        for vid, speed in zip(vehicle_ids, speeds_mps.tolist(), strict=True):
            set_speed(vid, speed)

    def slow_down(self, vehicle_id: str, speed_mps: float, duration_s: float) -> None:
        """Change speed linearly to speed_mps over duration_s (SUMO vehicle.slowDown); SUMO's car following
        takes over again afterwards (and may brake harder meanwhile, for safety)."""
        libsumo.vehicle.slowDown(vehicle_id, speed_mps, duration_s)

    def release_speed(self, vehicle_id: str) -> None:
        """Hand a vehicle's speed back to SUMO's car following (undo set_speeds)."""
        libsumo.vehicle.setSpeed(vehicle_id, -1.0)

    def change_lane(self, vehicle_id: str, lane_index: int, duration_s: float) -> None:
        """Request a change to lane `lane_index` of the current edge, kept for duration_s."""
        libsumo.vehicle.changeLane(vehicle_id, int(lane_index), duration_s)

    def best_lanes(self, vehicle_id: str) -> dict[int, tuple[int, float]]:
        """Per lane index of the vehicle's edge: (lanes to change for the route: > 0 left, < 0 right; metres
        from the lane's start that can be driven on it without changing), from SUMO's best lanes."""
        return {
            int(entry[0].rsplit("_", 1)[1]): (int(entry[3]), float(entry[1]))
            for entry in libsumo.vehicle.getBestLanes(vehicle_id)
        }

    def lane_info(self, lane_id: str) -> dict[str, object]:
        """Static facts of a lane: width, length, speed limit, lanes of its edge, and whether its links
        require a stop (all-way stop 'w' or stop sign 's'); then the junction ahead's centre and radius."""
        lane = libsumo.lane
        states = {link[5] for link in lane.getLinks(lane_id)}
        info = {
            "width_m": lane.getWidth(lane_id),
            "length_m": lane.getLength(lane_id),
            "max_speed_mps": lane.getMaxSpeed(lane_id),
            "lanes": libsumo.edge.getLaneNumber(lane.getEdgeID(lane_id)),
            "stop": bool(states & {"w", "s"}) and not lane_id.startswith(":"),
            "junction_xy_m": (np.nan, np.nan),
            "junction_radius_m": 0.0,
        }
        if info["stop"]:
            shape = np.array(libsumo.junction.getShape(libsumo.edge.getToJunction(lane.getEdgeID(lane_id))))
            centre = shape.mean(axis=0)
            info["junction_xy_m"] = (float(centre[0]), float(centre[1]))
            info["junction_radius_m"] = float(np.hypot(*(shape - centre).T).max())
        return info

    def close(self) -> None:
        """Stop SUMO (safe to call twice)."""
        if self.running:
            self.running = False
            with contextlib.suppress(Exception), self._stdout_to_log():  # a failed SUMO may refuse to close
                libsumo.close()
        self._restore_stderr()

    @contextlib.contextmanager
    def _stdout_to_log(self):
        """SUMO's own stdout (a configuration's <verbose>, statistics at the end) into sumo.log while it
        loads and closes, so that desim's output stays its own; stepping prints nothing there
        (--no-step-log), and desim's progress bar keeps the terminal."""
        sys.stdout.flush()
        saved = os.dup(1)
        log_fd = os.open(self.log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        os.dup2(log_fd, 1)
        os.close(log_fd)
        try:
            yield
        finally:
            LIBC.fflush(None)  # SUMO writes through C stdio: flush its buffer into the log first
            os.dup2(saved, 1)
            os.close(saved)

    def _redirect_stderr(self) -> None:
        log_fd = os.open(self.log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        self._saved_stderr_fd = os.dup(2)
        os.dup2(log_fd, 2)
        os.close(log_fd)

    def _restore_stderr(self) -> None:
        if self._saved_stderr_fd is not None:
            os.dup2(self._saved_stderr_fd, 2)
            os.close(self._saved_stderr_fd)
            self._saved_stderr_fd = None

    def _error_message(self, exc: Exception, fallback: str) -> str:
        text = str(exc).strip()
        logged = ""
        if self.log_path.is_file():
            lines = self.log_path.read_text(errors="replace").splitlines()
            logged = next((ln.removeprefix("Error: ").strip() for ln in lines if ln.startswith("Error:")), "")
        message = logged or (text if text and text != "Process Error" else fallback)
        return f"sumo: {message}"
