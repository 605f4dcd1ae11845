"""Cellular / cloud latency models: `sample_s(n, rng)` -> (n,) seconds >= 0 and `quantile_s(q)`.

Draws of n then m values from one stream are the draw of n + m (the contract checks it), so a caller may
draw ahead in blocks and hand them out in order: the same values.

Defaults are illustrative (unverified) and meet the 3GPP TS 22.186 budget of 25 ms at 90 % [REFERENCE].
"""

import numpy as np
from scipy.special import gammaincinv, ndtri

from radio_models.registry import model
from radio_models.validate import Model, check_real, real


def _q(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if np.any(~((q >= 0.0) & (q <= 1.0))):
        raise ValueError(f"q={q!r} is not allowed; allowed: 0 <= q <= 1")
    return q


@model("latency", "constant")
class Constant(Model):
    """Fixed delay; 25 ms = the TS 22.186 90 % budget."""

    latency_s: float = real(0.025, ge=0.0)

    def sample_s(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return np.full(n, float(self.latency_s))

    def quantile_s(self, q) -> np.ndarray:
        return np.full(np.shape(_q(q)), float(self.latency_s))[()]


@model("latency", "uniform")
class Uniform(Model):
    """Uniform on [low_s, high_s]."""

    low_s: float = real(0.0, ge=0.0)
    high_s: float = real(0.025, ge="low_s")

    def sample_s(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self.low_s, self.high_s, size=n)

    def quantile_s(self, q) -> np.ndarray:
        return self.low_s + _q(q) * (self.high_s - self.low_s)


@model("latency", "lognormal_latency")
class LognormalLatency(Model):
    """median_s * exp(sigma Z), Z standard normal ("lognormal" is taken by the shadowing model)."""

    median_s: float = real(0.010, gt=0.0)
    sigma: float = real(0.5, ge=0.0)

    def sample_s(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.lognormal(np.log(self.median_s), self.sigma, size=n)

    def quantile_s(self, q) -> np.ndarray:
        return self.median_s * np.exp(self.sigma * ndtri(_q(q)))


@model("latency", "shifted_gamma")
class ShiftedGamma(Model):
    """shift_s + Gamma(shape, scale_s); shift 2 ms = 5G transport and core [Coll-Perales et al. 2022]."""

    shift_s: float = real(0.002, ge=0.0)
    shape: float = real(2.0, gt=0.0)
    scale_s: float = real(0.005, gt=0.0)

    def sample_s(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.shift_s + rng.gamma(self.shape, self.scale_s, size=n)

    def quantile_s(self, q) -> np.ndarray:
        return self.shift_s + gammaincinv(self.shape, _q(q)) * self.scale_s  # Gamma's quantile


@model("latency", "empirical")
class Empirical(Model):
    """Measured delays resampled with replacement; default one sample at the 25 ms budget."""

    samples_s: tuple[float, ...] = (0.025,)

    def __post_init__(self) -> None:
        super().__post_init__()
        values = self.samples_s
        if isinstance(values, str | bytes) or np.ndim(values) != 1 or len(values) == 0:
            raise ValueError(f"samples_s={values!r} is not allowed; allowed: a non-empty list of delays >= 0")
        for i, value in enumerate(values):
            check_real(f"samples_s[{i}]", value, 0.0)
        object.__setattr__(self, "samples_s", tuple(float(v) for v in values))

    def sample_s(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.choice(np.asarray(self.samples_s), size=n, replace=True)

    def quantile_s(self, q) -> np.ndarray:
        return np.quantile(np.asarray(self.samples_s), _q(q))
