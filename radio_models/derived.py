"""Values derived from a frozen model's parameters, computed once and kept out of pickles.

Models cache such values with `functools.cached_property`, which writes to the instance `__dict__` and so
works on frozen dataclasses. Dataclass equality and hashing see only the fields, and `Derived` pickles
only the fields, so a copy (or a pickle written before a cache existed) recomputes the caches on use.
"""

from dataclasses import fields

import numpy as np

from radio_models.validate import Model


class Derived(Model):
    """Base of the frozen dataclass models holding cached values derived from their parameters."""

    def __getstate__(self) -> dict[str, object]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def constant(value: float) -> np.ndarray:
    """Read-only 0-d float64 array: a faster ufunc operand than a Python float for float64 arrays."""
    array = np.array(value, dtype=float)
    array.flags.writeable = False
    return array
