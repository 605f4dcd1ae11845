"""Shadowing models: `sample_db(tx_xy_m, rx_xy_m, rng)` -> extra loss in dB per link, and vehicle blockage.

Models that do not depend on positions also offer `sample_links_db(n, rng)`, the same draws for n links.
"""

import numbers

import numpy as np

from radio_models import compiled
from radio_models.registry import model
from radio_models.validate import Model, real

N_SINUSOIDS = 256
"""Terms of the sum-of-sinusoids random field (its marginal is Gaussian by the central limit theorem)."""


def _link_length_m(tx_xy_m, rx_xy_m) -> np.ndarray:
    return np.linalg.norm(np.asarray(rx_xy_m, dtype=float) - np.asarray(tx_xy_m, dtype=float), axis=-1)


@model("shadowing", "no_shadowing")
class NoShadowing(Model):
    """0 dB on every link."""

    def sample_db(self, tx_xy_m, rx_xy_m, rng: np.random.Generator) -> np.ndarray:
        return np.zeros(np.shape(tx_xy_m)[:-1])

    def sample_links_db(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """`sample_db` for n links (positions are not used)."""
        return np.zeros(n)

    compiled = (compiled.NO_SHADOWING, 0.0)
    """radio_models.compiled.shadowing_db's form of sample_links_db."""


@model("shadowing", "lognormal")
class Lognormal(Model):
    """I.i.d. zero-mean Gaussian loss in dB, sigma 3 dB (LOS, NLOSv) [3GPP TR 37.885]."""

    sigma_db: float = real(3.0, ge=0.0)

    def sample_db(self, tx_xy_m, rx_xy_m, rng: np.random.Generator) -> np.ndarray:
        return rng.normal(0.0, self.sigma_db, size=np.shape(tx_xy_m)[:-1])

    def sample_links_db(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """`sample_db` for n links (positions are not used): the same draws."""
        return rng.normal(0.0, self.sigma_db, size=n)

    @property
    def compiled(self) -> tuple[int, float]:
        """radio_models.compiled.shadowing_db's form of sample_links_db."""
        return compiled.NORMAL_SHADOWING, float(self.sigma_db)


@model("shadowing", "correlated_lognormal")
class CorrelatedLognormal(Model):
    """Spatially correlated log-normal shadowing, a fixed field given field_seed (rng unused).

    A unit Gaussian field g(p) = sqrt(2/K) sum cos(k_i . p + phase_i), with wave vectors k_i drawn from
    the isotropic bivariate Cauchy law of scale 1/decorrelation_m, has the exponential autocorrelation
    rho(r) = exp(-r / decorrelation_m) [Gudmundson 1991]. A link takes
    sigma_db * (g(tx) + g(rx)) / sqrt(2 (1 + rho(|tx - rx|))): symmetric in tx and rx, of std sigma_db, and
    nearly equal for two links whose ends are close. (decorrelation 20 m: desim's default, unverified)
    """

    sigma_db: float = real(3.0, ge=0.0)
    """3 dB (LOS, NLOSv) [3GPP TR 37.885]."""
    decorrelation_m: float = real(20.0, gt=0.0)
    field_seed: int = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        seed = self.field_seed
        if not isinstance(seed, numbers.Integral) or isinstance(seed, bool) or seed < 0:
            raise ValueError(f"field_seed={self.field_seed!r} is not allowed; allowed: an integer >= 0")

    def field(self, xy_m) -> np.ndarray:
        """Unit-variance field g at points of shape (..., 2)."""
        xy = np.asarray(xy_m, dtype=float)
        g = np.random.default_rng(self.field_seed)
        scale = np.abs(g.standard_normal((N_SINUSOIDS, 1))) * self.decorrelation_m
        wave = g.standard_normal((N_SINUSOIDS, 2)) / scale  # isotropic bivariate Cauchy / decorrelation_m
        phase = g.uniform(0.0, 2.0 * np.pi, N_SINUSOIDS)
        points, inverse = np.unique(xy.reshape(-1, 2), axis=0, return_inverse=True)
        values = np.sqrt(2.0 / N_SINUSOIDS) * np.cos(points @ wave.T + phase).sum(axis=1)
        return values[inverse.reshape(-1)].reshape(xy.shape[:-1])

    def sample_db(self, tx_xy_m, rx_xy_m, rng: np.random.Generator) -> np.ndarray:
        rho = np.exp(-_link_length_m(tx_xy_m, rx_xy_m) / self.decorrelation_m)
        return self.sigma_db * (self.field(tx_xy_m) + self.field(rx_xy_m)) / np.sqrt(2.0 * (1.0 + rho))


@model("shadowing", "vehicle_blockage")
class VehicleBlockage(Model):
    """NLOSv: blocked links lose N(9 + max(0, 15 log10 d - 41), 4.5) dB, others 0 [3GPP TR 37.885]."""

    def sample_db(self, tx_xy_m, rx_xy_m, rng: np.random.Generator, blocker_count) -> np.ndarray:
        d = np.maximum(_link_length_m(tx_xy_m, rx_xy_m), 1.0)
        mean_db = 9.0 + np.maximum(0.0, 15.0 * np.log10(d) - 41.0)
        loss_db = rng.normal(mean_db, 4.5)
        return np.where(np.asarray(blocker_count) >= 1, loss_db, 0.0)


def count_blockers(
    tx_xy_m,
    rx_xy_m,
    box_centers_xy_m,
    box_headings_rad,
    box_lengths_m,
    box_widths_m,
    *,
    exclude_tx=None,
    exclude_rx=None,
) -> np.ndarray:
    """Number of oriented rectangles that each tx-rx segment touches (heading: rad counter-clockwise from +x).

    Vectorised over links x boxes (memory O(n m)) with the slab test in each box's frame;
    exclude_tx / exclude_rx (n,) are the indices of the sender's and receiver's own boxes (< 0: none).
    """
    p0, p1 = np.asarray(tx_xy_m, dtype=float), np.asarray(rx_xy_m, dtype=float)
    centers = np.asarray(box_centers_xy_m, dtype=float).reshape(-1, 2)
    heading = np.asarray(box_headings_rad, dtype=float)
    half = np.stack(np.broadcast_arrays(np.asarray(box_lengths_m) / 2.0, np.asarray(box_widths_m) / 2.0), -1)
    cos_h, sin_h = np.cos(heading), np.sin(heading)
    rotation = np.stack([np.stack([cos_h, sin_h], -1), np.stack([-sin_h, cos_h], -1)], -2)  # world -> box

    start = np.einsum("mij,nmj->nmi", rotation, p0[:, None, :] - centers[None])
    step = np.einsum("mij,nj->nmi", rotation, p1 - p0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-half - start) / step, (half - start) / step
    moving = step != 0.0
    inside = np.abs(start) <= half
    t_low = np.where(moving, np.minimum(t1, t2), np.where(inside, -np.inf, np.inf))
    t_high = np.where(moving, np.maximum(t1, t2), np.where(inside, np.inf, -np.inf))
    hit = np.maximum(t_low.max(-1), 0.0) <= np.minimum(t_high.min(-1), 1.0)

    box = np.arange(len(centers))
    for own in (exclude_tx, exclude_rx):
        if own is not None:
            hit &= box[None, :] != np.asarray(own).reshape(-1, 1)
    return hit.sum(axis=1)
