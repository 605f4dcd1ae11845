"""Parameter checks for model constructors: one-line ValueErrors naming the parameter and what is allowed."""

import math
import numbers


def check_real(param: str, value: object, low: float = -math.inf, *, strict: bool = False) -> None:
    """Require a finite real number >= low (> low if strict)."""
    is_real = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if is_real and math.isfinite(value) and (value > low if strict else value >= low):
        return
    bound = "" if low == -math.inf else f" {'>' if strict else '>='} {low:g}"
    raise ValueError(f"{param}={value!r} is not allowed; allowed: a finite number{bound}")
