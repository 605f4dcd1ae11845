"""Parameter checks for model constructors: one-line ValueErrors naming the parameter and what is allowed.

A model declares a real parameter with its default and bounds, `shape: float = real(2.0, gt=0.0)` (as
pydantic's `Field(2.0, gt=0.0)` in desim.config); `Model.__post_init__` checks them in declaration order.
"""

import math
import numbers
from dataclasses import field, fields


def check_real(param: str, value: object, low: float = -math.inf, *, strict: bool = False) -> None:
    """Require a finite real number >= low (> low if strict)."""
    is_real = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if is_real and math.isfinite(value) and (value > low if strict else value >= low):
        return
    bound = "" if low == -math.inf else f" {'>' if strict else '>='} {low:g}"
    raise ValueError(f"{param}={value!r} is not allowed; allowed: a finite number{bound}")


def real(default: float | None, *, ge: float | str | None = None, gt: float | str | None = None):
    """A dataclass field for a finite real parameter >= ge or > gt (a number, or an earlier parameter's name).

    A default of None allows None (the parameter is optional).
    """
    if ge is not None and gt is not None:
        raise TypeError("real(): give ge or gt, not both")
    return field(default=default, metadata={"real": (gt if ge is None else ge, gt is not None)})


class Model:
    """Base of the models: construction checks the parameters declared with `real`.

    A model with more checks (types, lists, relations between parameters) extends `__post_init__`,
    calling `super().__post_init__()` first.
    """

    def __post_init__(self) -> None:
        for f in fields(self):
            if "real" not in f.metadata:
                continue
            value = getattr(self, f.name)
            if value is None and f.default is None:
                continue
            low, strict = f.metadata["real"]
            if isinstance(low, str):
                low = getattr(self, low)
            check_real(f.name, value, -math.inf if low is None else low, strict=strict)
