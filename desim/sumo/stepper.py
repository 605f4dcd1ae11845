"""The SUMO stepper: a kernel process at URGENT priority that advances SUMO to t_k = k * step_length_s.

At each step it registers departures, retires arrivals, refreshes the World and calls the step hooks.
A departing vehicle first gets what the fleet draws for it (role, sensor, stop-sign behaviour), so
every departure hook sees one typed `Departure`, whatever the order of the hooks. The run ends when
every vehicle has left (SUMO expects no more) or at duration_s; `finished` then fires.
"""

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from desim.errors import SumoError
from desim.kernel.env import TIME_RESOLUTION_S, Kernel, Priority
from desim.roles import Role
from desim.sumo.bridge import StepData, SumoBridge
from desim.world import World


@dataclass(frozen=True, slots=True)
class Departure:
    """A vehicle entering the network, with what the fleet drew for it."""

    vehicle_id: str
    t_s: float
    type_id: str
    length_m: float
    width_m: float
    role: Role
    bad_sensor: bool
    stop_runner: bool

    def static_columns(self) -> dict[str, object]:
        """The World's static columns of the vehicle."""
        return {
            "type_id": self.type_id,
            "length_m": self.length_m,
            "width_m": self.width_m,
            "role": int(self.role),
            "bad_sensor": self.bad_sensor,
        }


class Assigner(Protocol):
    """What the stepper asks at each departure (desim.fleet.Fleet)."""

    def assign(self, vehicle_id: str, t_s: float, described: dict[str, object]) -> Departure: ...


DepartureHook = Callable[[Departure], None]
ColumnHook = Callable[[str], dict[str, object]]
"""Extra static World columns of a departing vehicle (e.g. its schedule phases)."""
ArrivalHook = Callable[[str, float], None]
StepHook = Callable[[StepData], None]


class SumoStepper:
    """Drives SUMO from the kernel clock; see the module docstring."""

    def __init__(self, kernel: Kernel, bridge: SumoBridge, world: World, duration_s: float, fleet: Assigner):
        self.kernel, self.bridge, self.world, self.fleet = kernel, bridge, world, fleet
        self.step_length_s = bridge.step_length_s
        self.duration_s = duration_s
        self.column_hooks: list[ColumnHook] = []
        self.departure_hooks: list[DepartureHook] = []
        self.arrival_hooks: list[ArrivalHook] = []
        self.step_hooks: list[StepHook] = []
        self.steps = 0
        self.ended_by = ""
        self.finished = kernel.event()

    def start(self) -> None:
        """Start the stepping process (SUMO must be running)."""
        self.kernel.process(self._run())

    def _run(self):
        while True:
            t_s = (self.steps + 1) * self.step_length_s
            yield self.kernel.at(t_s, Priority.SUMO_STEP, "sumo.step")
            data = self.bridge.step()
            self.steps += 1
            if abs(data.states.t_s - self.kernel.now) > TIME_RESOLUTION_S * 10:
                raise SumoError(f"sumo: clock at {data.states.t_s:g} s, kernel at {self.kernel.now:g} s")
            self._apply(data)
            if self.bridge.expected_vehicles == 0:
                self.ended_by = "all_vehicles_left"
            elif self.kernel.now >= self.duration_s - TIME_RESOLUTION_S:
                self.ended_by = "duration"
            if self.ended_by:
                self.finished.succeed()
                return

    def _apply(self, data: StepData) -> None:
        for vid in data.departed:
            departure = self.fleet.assign(vid, self.kernel.now, self.bridge.describe(vid))
            static = departure.static_columns()
            for hook in self.column_hooks:
                static.update(hook(vid))
            self.world.depart(vid, **static)
            for hook in self.departure_hooks:
                hook(departure)
        for vid in data.arrived:
            for hook in self.arrival_hooks:
                hook(vid, data.states.t_s)
            self.world.retire(vid)
        self.world.update(data.states)
        for hook in self.step_hooks:
            hook(data)
