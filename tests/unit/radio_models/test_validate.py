import dataclasses

import pytest

from radio_models import registry
from radio_models.validate import Model, real


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoBounds(Model):
    low_s: float = real(0.0, ge=0.0)
    high_s: float = real(1.0, gt="low_s")
    cap_s: float | None = real(None, ge="high_s")
    offset_s: float = real(0.0)


def test_real_parameters_are_checked_in_declaration_order_with_their_bounds():
    assert TwoBounds().cap_s is None and TwoBounds(cap_s=1.0).cap_s == 1.0
    cases = [
        ({"low_s": -1.0}, "low_s=-1.0 is not allowed; allowed: a finite number >= 0"),
        ({"high_s": 0.0}, "high_s=0.0 is not allowed; allowed: a finite number > 0"),
        ({"low_s": 2.0}, "high_s=1.0 is not allowed; allowed: a finite number > 2"),
        ({"cap_s": 0.5}, "cap_s=0.5 is not allowed; allowed: a finite number >= 1"),
        ({"offset_s": float("inf")}, "offset_s=inf is not allowed; allowed: a finite number"),
        ({"low_s": "x", "high_s": -1.0}, "low_s='x' is not allowed"),
    ]
    for params, message in cases:
        with pytest.raises(ValueError, match=message):
            TwoBounds(**params)


def test_model_makes_a_frozen_keyword_only_registered_dataclass(monkeypatch):
    monkeypatch.setattr(registry, "_MODELS", dict(registry._MODELS))

    @registry.model("latency", "test_bounds")
    class Bounds(Model):
        low_s: float = real(0.0, ge=0.0)

    with pytest.raises(dataclasses.FrozenInstanceError):
        Bounds().low_s = 1.0
    with pytest.raises(TypeError):
        Bounds(0.0)
    with pytest.raises(ValueError, match="test_bounds: low_s=-1 is not allowed"):
        registry.create("test_bounds", low_s=-1)
    assert registry.kind_of("test_bounds") == "latency"
    assert registry.parameters("test_bounds") == {"low_s": 0.0}


def test_model_refuses_a_class_that_is_not_a_model_and_real_takes_one_bound_at_most():
    class Plain:
        pass

    with pytest.raises(TypeError, match="must subclass"):
        registry.model("latency", "test_plain")(Plain)
    with pytest.raises(TypeError, match="ge or gt"):
        real(1.0, ge=0.0, gt=0.0)
