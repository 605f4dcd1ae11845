"""AutonomousControl receives its collaborators by keyword at construction: a missing one fails there."""

import pytest

from desim.config import ControlSection
from desim.control.loop import CONTROL_SCHEMA, AutonomousControl
from desim.recorder import Recorder
from desim.roles import Role
from desim.sumo.stepper import Departure
from desim.world import World

COLLABORATORS = ("world", "bridge", "table", "period_s", "perception", "corrections", "fusion_window_s")


class Untouchable:
    """A collaborator that must only be stored: any use of it fails the test."""

    def __getattr__(self, name):
        raise AssertionError(f"used at construction: .{name}")


class DriverParams:
    """Stand-in for the bridge's one call at a departure: the vehicle type's SUMO parameters."""

    def driver_params(self, vehicle_id):
        return {
            "accel_mps2": 2.6,
            "decel_mps2": 4.5,
            "emergency_decel_mps2": 9.0,
            "tau_s": 1.0,
            "min_gap_m": 2.5,
            "max_speed_mps": 55.0,
            "speed_factor": 1.0,
        }


def collaborators(**replace):
    given = {
        "world": World(),
        "bridge": Untouchable(),
        "table": Recorder().table("control", CONTROL_SCHEMA),
        "period_s": 0.1,
        "perception": Untouchable(),
        "corrections": None,
        "fusion_window_s": 1.0,
    }
    return given | replace


def departure(vehicle_id, role, t_s=2.0):
    return Departure(vehicle_id, t_s, "passenger", 5.0, 1.8, role, bad_sensor=False, stop_runner=True)


@pytest.mark.parametrize("missing", COLLABORATORS)
def test_a_missing_collaborator_fails_at_construction(missing):
    given = collaborators()
    del given[missing]
    with pytest.raises(TypeError, match=missing):
        AutonomousControl(ControlSection(), **given)


def test_collaborators_are_keyword_only():
    with pytest.raises(TypeError, match="positional"):
        AutonomousControl(ControlSection(), *collaborators().values())


def test_construction_only_stores_and_the_summary_starts_at_zero():
    perception, corrections = Untouchable(), {}
    given = collaborators(perception=perception, corrections=corrections)
    control = AutonomousControl(ControlSection(), **given)
    assert control.perception is perception and control.corrections is corrections
    summary = control.summary()
    assert summary and all(key.startswith("control_") for key in summary)
    assert set(summary.values()) == {0}


def test_only_avs_are_kept_from_departure_to_arrival():
    control = AutonomousControl(ControlSection(), **collaborators(bridge=DriverParams()))
    control.on_departure(departure("av", Role.AV))
    control.on_departure(departure("car", Role.CONNECTED))
    assert list(control.avs) == ["av"] and control.avs["av"].depart_s == 2.0
    control.on_arrival("av", 9.0)
    control.on_arrival("car", 9.0)
    assert not control.avs
