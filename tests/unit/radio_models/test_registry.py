import pickle

import pytest

import radio_models
from radio_models import registry

EXPECTED = {
    "pathloss": [
        "free_space",
        "log_distance",
        "tgpp_highway_los",
        "tgpp_urban",
        "two_ray_interference",
        "unit_disk",
        "winner_b1",
    ],
    "shadowing": ["correlated_lognormal", "lognormal", "no_shadowing", "vehicle_blockage"],
    "fading": ["nakagami", "no_fading", "rayleigh"],
    "reception": ["nist", "ns3_table", "sensitivity", "sinr"],
    "latency": ["constant", "empirical", "lognormal_latency", "shifted_gamma", "uniform"],
}


def test_importing_the_package_registers_every_model():
    assert radio_models.available() == EXPECTED
    assert radio_models.available("fading") == EXPECTED["fading"]
    assert radio_models.kind_of("winner_b1") == "pathloss"


def test_create_passes_parameters_and_keeps_defaults():
    model = radio_models.create("log_distance", exponent=3.0)
    assert (model.exponent, model.reference_m, model.frequency_hz) == (3.0, 1.0, 5.89e9)
    assert model.name == "log_distance" and model.kind == "pathloss"
    assert pickle.loads(pickle.dumps(model)) == model


def test_unknown_name_lists_the_available_ones_on_one_line():
    with pytest.raises(ValueError) as err:
        radio_models.create("free_spaec")
    message = str(err.value)
    assert "free_spaec" in message and "\n" not in message
    assert all(name in message for names in EXPECTED.values() for name in names)
    with pytest.raises(ValueError, match="free_spaec"):
        radio_models.kind_of("free_spaec")


def test_unknown_parameter_names_it_and_the_allowed_ones():
    with pytest.raises(ValueError) as err:
        radio_models.create("nakagami", m_nearr=2.0)
    message = str(err.value)
    assert "m_nearr" in message and "m_near" in message and "breakpoint2_m" in message


@pytest.mark.parametrize(
    ("name", "params", "param"),
    [
        ("lognormal", {"sigma_db": -1.0}, "sigma_db"),
        ("lognormal", {"sigma_db": "3"}, "sigma_db"),
        ("unit_disk", {"range_m": float("nan")}, "range_m"),
        ("free_space", {"frequency_hz": 0}, "frequency_hz"),
        ("nakagami", {"m_far": 0.2}, "m_far"),
        ("nakagami", {"breakpoint2_m": 50.0}, "breakpoint2_m"),
        ("log_distance", {"breakpoint_m": 0.5}, "breakpoint_m"),
        ("tgpp_urban", {"los": "yes"}, "los"),
        ("winner_b1", {"tx_height_m": 0.4}, "environment_height_m"),
        ("sinr", {"thresholds_db": [10.0, 11.0]}, "thresholds_db"),
        ("uniform", {"low_s": 0.2, "high_s": 0.1}, "high_s"),
        ("empirical", {"samples_s": []}, "samples_s"),
        ("empirical", {"samples_s": [0.1, -0.1]}, "samples_s[1]"),
        ("correlated_lognormal", {"field_seed": 1.5}, "field_seed"),
    ],
)
def test_invalid_values_name_the_parameter_and_what_is_allowed(name, params, param):
    with pytest.raises(ValueError) as err:
        radio_models.create(name, **params)
    message = str(err.value)
    assert message.startswith(f"{name}: ") and param in message and "allowed" in message


def test_register_refuses_duplicate_names_and_unknown_kinds():
    class Other:
        pass

    with pytest.raises(ValueError, match="already registered"):
        registry.register("latency", "rayleigh")(Other)
    with pytest.raises(ValueError, match="pathloss"):
        registry.register("antenna", "dipole")
    with pytest.raises(ValueError, match="latency"):
        radio_models.available("antenna")


def test_sequences_from_config_are_stored_as_tuples():
    assert radio_models.create("empirical", samples_s=[0.1, 0.2]).samples_s == (0.1, 0.2)
    assert radio_models.create("sinr", thresholds_db=[5] * 8).thresholds_db == (5.0,) * 8
