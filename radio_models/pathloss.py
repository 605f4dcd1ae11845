"""Path-loss models: `loss_db(distance_m)` of the horizontal antenna separation, vectorised.

Distances below 1 m are clamped to 1 m. Formulas that take the line-of-sight distance use the direct
ray sqrt(d^2 + (ht - hr)^2), equal to d for the default equal antenna heights.

Terms that depend only on the parameters are computed once per instance (`functools.cached_property`),
so a call costs only the array operations on the distances.
"""

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np

from radio_models import compiled
from radio_models.derived import Derived, constant
from radio_models.registry import model
from radio_models.validate import real

SPEED_OF_LIGHT_M_S = 299_792_458.0
MIN_DISTANCE_M = 1.0

_MIN_DISTANCE = constant(MIN_DISTANCE_M)
_ONE, _TWO, _TEN = constant(1.0), constant(2.0), constant(10.0)


@dataclass(frozen=True, kw_only=True)
class PathLoss(Derived):
    """Carrier frequency and antenna heights shared by every path-loss model."""

    frequency_hz: float = real(5.89e9, gt=0.0)
    """Channel 178 (CCH) [REFERENCE IEEE 1609.4]."""
    tx_height_m: float = real(1.5, gt=0.0)
    """Vehicle antenna height h = 1.5 m [REFERENCE Propagation, WINNER+ B1]."""
    rx_height_m: float = real(1.5, gt=0.0)
    """Vehicle antenna height h = 1.5 m [REFERENCE Propagation, WINNER+ B1]."""
    finite: ClassVar[bool] = True
    """loss_db is finite at every distance (False: it may be +inf, out of range)."""

    @property
    def wavelength_m(self) -> float:
        return SPEED_OF_LIGHT_M_S / self.frequency_hz

    def loss_db(self, distance_m) -> np.ndarray:
        """Path loss in dB for each horizontal distance (same shape)."""
        return self._loss_db(np.maximum(np.asarray(distance_m, dtype=float), _MIN_DISTANCE))

    @cached_property
    def _height_gap_m(self) -> float | None:
        """ht - hr, None for equal heights (the direct ray is then d itself: sqrt(d^2) == d exactly)."""
        gap = float(self.tx_height_m - self.rx_height_m)
        return None if gap == 0.0 else gap

    @cached_property
    def _free_space_factor(self) -> np.ndarray:
        """4 pi f / c per metre of the direct ray."""
        return constant(4.0 * np.pi * self.frequency_hz / SPEED_OF_LIGHT_M_S)

    def _direct_m(self, d: np.ndarray) -> np.ndarray:
        gap = self._height_gap_m
        return d if gap is None else np.hypot(d, gap)

    def _free_space_db(self, d_direct: np.ndarray) -> np.ndarray:
        return 20.0 * np.log10(d_direct * self._free_space_factor)

    def _loss_db(self, d: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    @cached_property
    def compiled(self) -> tuple[int, np.ndarray] | None:
        """(code, params) of radio_models.compiled.loss_db giving loss_db's values, or None (no compiled
        form: unequal antenna heights, or a model without one)."""
        terms = None if self._height_gap_m is not None else self._compiled_terms()
        return None if terms is None else (terms[0], np.array(terms[1:], dtype=float))

    def _compiled_terms(self) -> tuple | None:
        return None


@model("pathloss", "unit_disk")
class UnitDisk(PathLoss):
    """0 dB up to range_m, +inf beyond (range 300 m: desim's default, unverified)."""

    range_m: float = real(300.0, ge=0.0)
    finite: ClassVar[bool] = False

    def _loss_db(self, d):
        return np.where(self._direct_m(d) <= self.range_m, 0.0, np.inf)


@model("pathloss", "free_space")
class FreeSpace(PathLoss):
    """FSPL = 20 log10(4 pi d f / c) [REFERENCE Propagation]."""

    def _loss_db(self, d):
        return self._free_space_db(self._direct_m(d))

    def _compiled_terms(self):
        return compiled.FREE_SPACE, float(self._free_space_factor)


@model("pathloss", "log_distance")
class LogDistance(PathLoss):
    """PL(d) = PL(d0) + 10 n log10(d / d0), optional second slope beyond a breakpoint [REFERENCE]."""

    exponent: float = real(2.0, gt=0.0)
    """Free-space exponent."""
    reference_m: float = real(1.0, gt=0.0)
    reference_loss_db: float | None = real(None)
    """None: free-space loss at reference_m."""
    breakpoint_m: float | None = real(None, gt="reference_m")
    """None: single slope."""
    exponent2: float = real(4.0, gt=0.0)
    """Beyond breakpoint_m; 4 = the 40 log10 d slope of WINNER+ B1 beyond its breakpoint [REFERENCE]."""

    @cached_property
    def _terms(self) -> tuple:
        """PL(d0) and the slopes 10 n, 10 n2."""
        if self.reference_loss_db is None:
            reference_db = float(self._free_space_db(np.float64(self.reference_m)))
        else:
            reference_db = float(self.reference_loss_db)
        return constant(reference_db), constant(10.0 * self.exponent), constant(10.0 * self.exponent2)

    def _loss_db(self, d):
        d = self._direct_m(d)
        reference_db, slope, slope2 = self._terms
        if self.breakpoint_m is None:
            ratio = d if self.reference_m == 1.0 else d / self.reference_m
            return reference_db + slope * np.log10(ratio)
        first = slope * np.log10(np.minimum(d, self.breakpoint_m) / self.reference_m)
        second = slope2 * np.log10(np.maximum(d, self.breakpoint_m) / self.breakpoint_m)
        return reference_db + first + second

    def _compiled_terms(self):
        reference_db, slope, slope2 = map(float, self._terms)
        if self.breakpoint_m is None:
            return compiled.LOG_DISTANCE, reference_db, slope, self.reference_m
        return compiled.LOG_DISTANCE_BREAK, reference_db, slope, slope2, self.reference_m, self.breakpoint_m


@model("pathloss", "two_ray_interference")
class TwoRayInterference(PathLoss):
    """Direct + ground-reflected ray with reflection coefficient G [Sommer & Dressler 2011; Veins].

    L = (4 pi d / lambda)^2 / ((1 + G cos phi)^2 + G^2 sin^2 phi), phi = 2 pi (d_dir - d_ref) / lambda,
    G = (sin t - sqrt(eps_r - cos^2 t)) / (sin t + sqrt(eps_r - cos^2 t)), sin t = (ht + hr) / d_ref,
    cos t = d / d_ref. Evaluated with G = (H - r) / (H + r), H = ht + hr, r = d_ref sqrt(eps_r - cos^2 t)
    = sqrt((eps_r - 1) d^2 + eps_r H^2) (numerator and denominator times d_ref), the same value.
    """

    epsilon_r: float = real(1.02, ge=1.0)
    """Relative permittivity of the road [Veins TwoRayInterferenceModel]."""

    @cached_property
    def _terms(self) -> tuple:
        ht, hr, lam, eps = self.tx_height_m, self.rx_height_m, self.wavelength_m, self.epsilon_r
        h_sum = ht + hr
        gap2 = None if self._height_gap_m is None else constant((ht - hr) ** 2)
        return (
            gap2,
            constant(h_sum**2),
            constant(h_sum),
            constant(eps - 1.0),
            constant(eps * h_sum**2),
            constant(2.0 * np.pi / lam),
            constant((4.0 * np.pi / lam) ** 2),
        )

    def _loss_db(self, d):
        if d.ndim == 0:
            return self._loss_db(np.reshape(d, 1))[0]
        gap2, h_sum2, h_sum, eps_minus_1, eps_h_sum2, phase_per_m, free_space2 = self._terms
        # |1 + G e^(i phi)|^2 = 1 + G (2 cos phi + G); every temporary is fresh, so each step writes into
        # a buffer it no longer needs
        d2 = d * d
        d_ref = np.sqrt(np.add(d2, h_sum2))
        d_dir = d if gap2 is None else np.sqrt(d2 + gap2)
        r = np.multiply(eps_minus_1, d2)
        np.sqrt(np.add(r, eps_h_sum2, r), r)
        denominator = np.add(h_sum, r)
        gamma = np.divide(np.subtract(h_sum, r, r), denominator, r)  # G
        phi = np.multiply(np.subtract(d_dir, d_ref, d_ref), phase_per_m, d_ref)
        interference = np.multiply(np.cos(phi, phi), _TWO, phi)
        np.add(interference, gamma, interference)
        np.add(np.multiply(interference, gamma, interference), _ONE, interference)
        loss = np.divide(np.multiply(d2, free_space2, d2), interference, d2)
        return np.multiply(np.log10(loss, loss), _TEN, loss)

    def _compiled_terms(self):
        return compiled.TWO_RAY, *map(float, self._terms[1:])


@model("pathloss", "tgpp_highway_los")
class TgppHighwayLos(PathLoss):
    """Highway LOS 32.4 + 20 log10 d + 20 log10 f_GHz [3GPP TR 37.885]."""

    @cached_property
    def _intercept_db(self) -> np.ndarray:
        return constant(32.4 + 20.0 * np.log10(self.frequency_hz / 1e9))

    def _loss_db(self, d):
        return self._intercept_db + 20.0 * np.log10(self._direct_m(d))

    def _compiled_terms(self):
        return compiled.LOG_SLOPE, float(self._intercept_db), 20.0


@model("pathloss", "tgpp_urban")
class TgppUrban(PathLoss):
    """Urban LOS 38.77 + 16.7 log10 d + 18.2 log10 f, NLOS 36.85 + 30 log10 d + 18.9 log10 f [TR 37.885]."""

    los: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.los, bool):
            raise ValueError(f"los={self.los!r} is not allowed; allowed: true, false")

    @cached_property
    def _terms(self) -> tuple:
        log_f = np.log10(self.frequency_hz / 1e9)
        if self.los:
            return constant(38.77 + 18.2 * log_f), constant(16.7)
        return constant(36.85 + 18.9 * log_f), constant(30.0)

    def _loss_db(self, d):
        intercept_db, slope = self._terms
        return intercept_db + slope * np.log10(self._direct_m(d))

    def _compiled_terms(self):
        return compiled.LOG_SLOPE, *map(float, self._terms)


@model("pathloss", "winner_b1")
class WinnerB1(PathLoss):
    """WINNER+ B1 LOS with effective heights, breakpoint and free-space floor [UMH 802.11p model]."""

    environment_height_m: float = real(0.5, ge=0.0)
    """h_env [REFERENCE Propagation, WINNER+ B1]."""

    def __post_init__(self) -> None:
        super().__post_init__()
        low = min(self.tx_height_m, self.rx_height_m)
        if self.environment_height_m >= low:
            raise ValueError(
                f"environment_height_m={self.environment_height_m!r} is not allowed; "
                f"allowed: below both antenna heights ({low:g} m)"
            )

    @cached_property
    def _terms(self) -> tuple:
        """Breakpoint 4 h't h'r f / c and the near, far and floor intercepts (dB)."""
        f_ghz = self.frequency_hz / 1e9
        ht, hr = self.tx_height_m - self.environment_height_m, self.rx_height_m - self.environment_height_m
        breakpoint_m = 4.0 * ht * hr * self.frequency_hz / SPEED_OF_LIGHT_M_S
        near = 27.0 + 20.0 * np.log10(f_ghz)
        far = 7.56 - 17.3 * np.log10(ht) - 17.3 * np.log10(hr) + 2.7 * np.log10(f_ghz)
        floor = 46.4 + 20.0 * np.log10(f_ghz / 5.0)
        return constant(breakpoint_m), constant(near), constant(far), constant(floor)

    def _loss_db(self, d):
        breakpoint_m, near_db, far_db, floor_db = self._terms
        d = self._direct_m(d)
        log_d = np.log10(d)
        near = 22.7 * log_d + near_db
        far = 40.0 * log_d + far_db
        floor = 20.0 * log_d + floor_db
        return np.maximum(np.where(d <= breakpoint_m, near, far), floor)

    def _compiled_terms(self):
        return compiled.WINNER_B1, *map(float, self._terms)
