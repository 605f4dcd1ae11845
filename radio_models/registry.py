"""Registry of radio models: classes registered by name under a kind, built by `create(name, **params)`."""

import inspect
from dataclasses import dataclass, field
from typing import dataclass_transform

from radio_models.validate import Model, real

KINDS = ("pathloss", "shadowing", "fading", "reception", "latency")

_MODELS: dict[str, tuple[str, type]] = {}


def register(kind: str, name: str):
    """Class decorator registering a model under a kind; names are unique across kinds."""
    if kind not in KINDS:
        raise ValueError(f"unknown model kind {kind!r}; allowed: {', '.join(KINDS)}")

    def decorate(cls: type) -> type:
        if name in _MODELS and _MODELS[name][1] is not cls:
            raise ValueError(f"radio model name {name!r} is already registered as {_MODELS[name][0]}")
        _MODELS[name] = (kind, cls)
        cls.name, cls.kind = name, kind
        return cls

    return decorate


@dataclass_transform(kw_only_default=True, frozen_default=True, field_specifiers=(field, real))
def model(kind: str, name: str):
    """Class decorator of a model (a `Model` subclass): a frozen keyword-only dataclass, registered."""

    def decorate(cls: type) -> type:
        if not issubclass(cls, Model):
            raise TypeError(f"radio model {name!r}: {cls.__name__} must subclass radio_models.validate.Model")
        return register(kind, name)(dataclass(frozen=True, kw_only=True)(cls))

    return decorate


def available(kind: str | None = None) -> dict[str, list[str]] | list[str]:
    """Registered names: a sorted list for one kind, or a dict kind -> names."""
    if kind is None:
        return {k: available(k) for k in KINDS}
    if kind not in KINDS:
        raise ValueError(f"unknown model kind {kind!r}; allowed: {', '.join(KINDS)}")
    return sorted(n for n, (k, _) in _MODELS.items() if k == kind)


def _lookup(name: str) -> tuple[str, type]:
    if name not in _MODELS:
        listing = "; ".join(f"{k}: {', '.join(names)}" for k, names in available().items())
        raise ValueError(f"unknown radio model {name!r}; available: {listing}")
    return _MODELS[name]


def kind_of(name: str) -> str:
    """The kind a registered name belongs to."""
    return _lookup(name)[0]


def parameters(name: str) -> dict[str, object]:
    """Constructor parameters of a registered model and their defaults."""
    sig = inspect.signature(_lookup(name)[1])
    return {p.name: p.default for p in sig.parameters.values()}


def create(name: str, **params):
    """Instance of the model registered as `name`; bad names or parameters raise a one-line ValueError."""
    cls = _lookup(name)[1]
    allowed = parameters(name)
    for param in params:
        if param not in allowed:
            raise ValueError(
                f"{name}: unknown parameter {param!r}; allowed: {', '.join(allowed) or '(none)'}"
            )
    try:
        return cls(**params)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
