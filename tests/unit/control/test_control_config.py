"""The [control] table: defaults, overrides, and one-line errors for bad values."""

import pytest

from desim.config import ControlSection, load_scenario
from desim.errors import ConfigError


def test_defaults_take_idm_parameters_from_the_vehicle_type():
    c = ControlSection()
    assert c.enabled and c.accel_mps2 is None and c.decel_mps2 is None and c.time_headway_s is None
    assert c.min_gap_m is None and c.idm_delta == 4.0 and c.safe_decel_mps2 == 4.0
    assert c.lane_change_threshold_mps2 == 0.1 and c.keep_right_bias_mps2 == 0.3 and c.yield_window_s == 6.5


def test_overrides_and_errors():
    config, _ = load_scenario("lane_change/setting1", ["control.enabled=false", "control.accel_mps2=1.5"])
    assert not config.control.enabled and config.control.accel_mps2 == 1.5
    with pytest.raises(ConfigError, match=r"control\.yield_window_s"):
        load_scenario("lane_change/setting1", ["control.yield_window_s=-1"])
    with pytest.raises(ConfigError, match=r"control\.idm_a: unknown key; allowed here: enabled"):
        load_scenario("lane_change/setting1", ["control.idm_a=1"])
