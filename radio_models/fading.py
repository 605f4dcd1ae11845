"""Small-scale fading: `sample_gain(distance_m, rng)` -> linear power gains of mean 1; `m(distance_m)`.

`compiled`: (code, band bounds, shapes) of radio_models.compiled.fading_gains (the same draws, compiled).
"""

from functools import cached_property

import numpy as np

from radio_models import compiled
from radio_models.derived import Derived, constant
from radio_models.registry import model
from radio_models.validate import Model, real

M_MIN = 0.5
"""Nakagami-m is defined for m >= 1/2."""


@model("fading", "no_fading")
class NoFading(Model):
    """Gain 1 (Nakagami m = inf)."""

    def m(self, distance_m) -> np.ndarray:
        return np.full(np.shape(distance_m), np.inf)

    def sample_gain(self, distance_m, rng: np.random.Generator) -> np.ndarray:
        return np.ones(np.shape(distance_m))

    compiled = (compiled.NO_FADING, np.zeros(0), np.zeros(0))


@model("fading", "rayleigh")
class Rayleigh(Model):
    """Exponential power gain of mean 1 (Nakagami m = 1) [REFERENCE Propagation]."""

    def m(self, distance_m) -> np.ndarray:
        return np.ones(np.shape(distance_m))

    def sample_gain(self, distance_m, rng: np.random.Generator) -> np.ndarray:
        return rng.exponential(1.0, size=np.shape(distance_m))

    compiled = (compiled.EXPONENTIAL_FADING, np.zeros(0), np.zeros(0))


@model("fading", "nakagami")
class Nakagami(Derived):
    """Gamma(m, 1/m) power gain; m = 1.5 below 80 m, 0.75 beyond, optional second break [Veins; ns-3]."""

    m_near: float = real(1.5, ge=M_MIN)
    m_far: float = real(0.75, ge=M_MIN)
    breakpoint_m: float = real(80.0, ge=0.0)
    breakpoint2_m: float | None = real(None, gt="breakpoint_m")
    """None: no second break; ns-3 uses 200 m."""
    m_far2: float = real(0.75, ge=M_MIN)
    """Beyond breakpoint2_m; ns-3 default m2 = 0.75."""

    def m(self, distance_m) -> np.ndarray:
        d = np.asarray(distance_m, dtype=float)
        second = np.inf if self.breakpoint2_m is None else self.breakpoint2_m
        return np.where(d < self.breakpoint_m, self.m_near, np.where(d < second, self.m_far, self.m_far2))

    @cached_property
    def _bands(self) -> tuple[tuple[np.ndarray, ...], tuple[float, ...]]:
        """Upper bounds and shapes of the distance bands of constant m, as `m` assigns them.

        Bands [0, b1), [b1, b2), [b2, inf] + NaN with b2 = inf when there is no second break (so m_far2
        applies only at d = inf or NaN, as in `m`); neighbouring bands of equal m are merged.
        """
        second = np.inf if self.breakpoint2_m is None else self.breakpoint2_m
        bounds, shapes = [], [float(self.m_near)]
        for bound, shape in ((self.breakpoint_m, self.m_far), (second, self.m_far2)):
            if float(shape) != shapes[-1]:
                bounds.append(constant(bound))
                shapes.append(float(shape))
        return tuple(bounds), tuple(shapes)

    @cached_property
    def compiled(self) -> tuple[int, np.ndarray, np.ndarray]:
        bounds, shapes = self._bands
        return compiled.GAMMA_FADING, np.array(bounds, dtype=float), np.array(shapes, dtype=float)

    def sample_gain(self, distance_m, rng: np.random.Generator) -> np.ndarray:
        """Gamma(m, 1/m) draws, one `rng.gamma` call with a scalar shape per band of constant m (nearest
        band first), each band's draws filling its elements in order."""
        d = np.asarray(distance_m, dtype=float)
        bounds, shapes = self._bands
        if d.ndim == 0:
            m = shapes[sum(not d < bound for bound in bounds)]
            return rng.gamma(m, 1.0 / m)
        if not bounds:
            return rng.gamma(shapes[0], 1.0 / shapes[0], d.shape)
        if len(bounds) == 1:  # the usual near / far split: the same draws as the general loop below
            near = d < bounds[0]
            n = np.count_nonzero(near)
            if n == 0 or n == d.size:
                m = shapes[0] if n else shapes[1]
                return rng.gamma(m, 1.0 / m, d.shape)
            gain = np.empty(d.shape)
            gain[near] = rng.gamma(shapes[0], 1.0 / shapes[0], n)
            gain[~near] = rng.gamma(shapes[1], 1.0 / shapes[1], d.size - n)
            return gain
        gain = np.empty(d.shape)
        below_previous = None
        for bound, m in zip(bounds, shapes, strict=False):
            below = d < bound
            band = below if below_previous is None else below ^ below_previous
            n = np.count_nonzero(band)
            if n == d.size:
                return rng.gamma(m, 1.0 / m, d.shape)
            if n:
                gain[band] = rng.gamma(m, 1.0 / m, n)
            below_previous = below
        band = ~below_previous
        n = np.count_nonzero(band)
        if n == d.size:
            return rng.gamma(shapes[-1], 1.0 / shapes[-1], d.shape)
        if n:
            gain[band] = rng.gamma(shapes[-1], 1.0 / shapes[-1], n)
        return gain
