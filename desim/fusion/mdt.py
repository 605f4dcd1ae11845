"""Comparing a local Gaussian with a fused one: the Maximum Deviation Test (thesis §3.2.4) and the
alternatives the thesis weighs against it, Kolmogorov-Smirnov and Kullback-Leibler.

Every test takes (mean_local, sigma_local, mean_fused, sigma_fused), standard deviations > 0 and
finite, broadcast against each other (scalars or arrays of pairs), and returns (statistic,
converged); `compare(method, ...)` picks one by name.

The MDT ("mdt", the default) is the thesis's: the two CDFs' percentile *values* (quantiles, metres of
range) are compared, one point per percentile within the tolerance, a relative deviation of the fused
percentile value (see `max_deviation_test`). "mdt_cdf" is a variant that compares the CDFs' *levels*
at the pooled percentiles (tolerance in CDF units); the KS and KL thresholds are the values a pure
mean shift takes when its KS distance equals that CDF tolerance, so those three agree on where "the
same reading" ends.
"""

import numpy as np
from scipy.special import ndtr, ndtri

from desim.fusion import mdt_core
from desim.fusion.mdt_core import BAD_PAIRS

MDT_TOLERANCE = 0.05  # thesis §3.2.4 example: "tolerance level 5 percent (deviation)"
MDT_THRESHOLD = 95  # thesis §3.2.4 example: converge with at least 95 agreeing percentiles
MDT_PERCENTILES = (np.arange(100) + 0.5) / 100  # mid-points of the 100 equal-mass bins
_Z_PERCENTILES = ndtri(MDT_PERCENTILES)  # standard normal quantile of each percentile
CDF_TOLERANCE = 0.05  # "mdt_cdf": the same 5 %, in CDF units (5 percentage points)
KS_THRESHOLD = CDF_TOLERANCE  # sup |F1 - F2| the CDF variant tolerates at every percentile
# KL = d^2 / 2 of the mean shift d (in sigmas) whose KS distance 2 Phi(d/2) - 1 is the CDF tolerance
KL_THRESHOLD = 0.5 * (2.0 * ndtri(0.5 + CDF_TOLERANCE / 2)) ** 2
_TAIL_SIGMAS = 12.0  # beyond m +- 12 s both CDFs are within 2e-33 of 0 or 1: no percentile, no deviation
_BISECTIONS = 52  # halvings of each monotone piece of [m - 12 s, m + 12 s]: to float resolution


def _pairs(mean_local, sigma_local, mean_fused, sigma_fused, *, check: bool = True):
    """The four inputs broadcast to one shape, flattened, and that shape; sigmas checked > 0, finite (unless
    `check` is False: the caller checks)."""
    given = (mean_local, sigma_local, mean_fused, sigma_fused)
    if all(type(a) is np.ndarray and a.ndim == 1 and a.dtype == np.float64 for a in given) and (
        len(mean_local) == len(sigma_local) == len(mean_fused) == len(sigma_fused)
    ):  # already pairs (fusion's decisions pass them so): nothing to broadcast
        m1, s1, m2, s2 = given
        shape = m1.shape
    else:
        arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in given))
        m1, s1, m2, s2 = (a.reshape(-1) for a in arrays)
        shape = arrays[0].shape
    if check and not (
        (np.isfinite(m1) & np.isfinite(m2)).all() and ((s1 > 0) & (s2 > 0) & np.isfinite(s1 + s2)).all()
    ):
        raise ValueError(BAD_PAIRS)
    return m1, s1, m2, s2, shape


def _ordered(m1, s1, m2, s2):
    """The pair, narrower (then lower) Gaussian first: makes symmetric tests exactly symmetric in floats."""
    swap = (s1 > s2) | ((s1 == s2) & (m1 > m2))
    return np.where(swap, m2, m1), np.where(swap, s2, s1), np.where(swap, m1, m2), np.where(swap, s1, s2)


def _density_crossings(m1, s1, m2, s2) -> tuple[np.ndarray, np.ndarray]:
    """The two x where the Gaussian densities cross (nan or +-inf where there are fewer).

    They solve a x^2 + b x + c = 0, a = 1/s1^2 - 1/s2^2, b = -2 (m1/s1^2 - m2/s2^2),
    c = m1^2/s1^2 - m2^2/s2^2 - 2 (ln s2 - ln s1); the stable root pair q/a, c/q (Numerical Recipes
    §5.6) also covers a = 0 (equal sigmas: one crossing, the other root at infinity).
    """
    a = 1.0 / s1**2 - 1.0 / s2**2
    b = -2.0 * (m1 / s1**2 - m2 / s2**2)
    c = m1**2 / s1**2 - m2**2 / s2**2 - 2.0 * (np.log(s2) - np.log(s1))
    with np.errstate(divide="ignore", invalid="ignore"):
        q = -0.5 * (b + np.copysign(np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0)), b))
        return q / a, c / q


def _cdf_gap(x, m1, s1, m2, s2) -> np.ndarray:
    """F1(x) - F2(x) of the two Gaussians."""
    return ndtr((x - m1) / s1) - ndtr((x - m2) / s2)


def _agreeing_percentiles(m1, s1, m2, s2, tolerance) -> np.ndarray:
    """(n,) count of the k with |F1 - F2| <= tolerance at M's p_k-quantile x_k (M = (N1 + N2)/2).

    Where p_k <= tolerance/2 (or >= 1 - tolerance/2), F1 + F2 = 2 p_k <= tolerance (or the same for
    the survival functions) forces |F1 - F2| <= tolerance: those always agree, counted exactly (there
    float rounding would otherwise decide ties). Elsewhere: F1 - F2 is monotone between the density
    crossings, so on each of those <= 3 pieces the agreeing x form one interval [enter, exit] (its
    ends found by bisection for the levels -+tolerance), and x_k lies in it iff p_k lies in
    [M(enter), M(exit)), M being increasing (half-open: pieces share ends). Same count as evaluating
    at every x_k.
    """
    m1, s1, m2, s2 = (v[:, None, None] for v in (m1, s1, m2, s2))
    lo = np.minimum(m1 - _TAIL_SIGMAS * s1, m2 - _TAIL_SIGMAS * s2)
    hi = np.maximum(m1 + _TAIL_SIGMAS * s1, m2 + _TAIL_SIGMAS * s2)
    crossings = np.concatenate(_density_crossings(m1, s1, m2, s2), axis=1)  # (n, 2, 1)
    inner = np.sort(np.clip(np.where(np.isnan(crossings), hi, crossings), lo, hi), axis=1)
    u, v = np.concatenate((lo, inner), axis=1), np.concatenate((inner, hi), axis=1)  # (n, 3, 1) pieces
    rising = np.where(_cdf_gap(v, m1, s1, m2, s2) >= _cdf_gap(u, m1, s1, m2, s2), 1.0, -1.0)
    a, b = np.broadcast_to(u, (*u.shape[:2], 2)), np.broadcast_to(v, (*v.shape[:2], 2))
    for _ in range(_BISECTIONS):  # g = rising (F1 - F2) increases: enter = sup g < -tol, exit = sup g <= tol
        mid = 0.5 * (a + b)
        g = rising * _cdf_gap(mid, m1, s1, m2, s2)
        below = np.stack((g[..., 0] < -tolerance, g[..., 1] <= tolerance), axis=-1)
        a, b = np.where(below, mid, a), np.where(below, b, mid)
    t = 0.5 * (a + b)
    pooled = 0.5 * (ndtr((t - m1) / s1) + ndtr((t - m2) / s2))  # M at enter, exit
    start, end = pooled[..., 0], pooled[..., 1]
    levels = MDT_PERCENTILES
    tails = (levels <= tolerance / 2) | (levels >= 1 - tolerance / 2)
    interior = levels[~tails]
    inside = np.searchsorted(interior, end) - np.searchsorted(interior, start)
    return np.count_nonzero(tails) + np.maximum(inside, 0).sum(axis=1)


def cdf_deviation_test(
    mean_local, sigma_local, mean_fused, sigma_fused, tolerance=CDF_TOLERANCE, threshold=MDT_THRESHOLD
):
    """The MDT variant on CDF levels ("mdt_cdf"): (score 0..100, converged = score >= threshold).

    Definition: the percentiles are the 100 mid-bin levels p_k = (k + 0.5)/100, k = 0..99, of the
    pooled distribution M = (N_local + N_fused)/2; x_k is M's p_k-quantile. The score counts the k
    with |F_local(x_k) - F_fused(x_k)| <= tolerance, tolerance in CDF units (0.05 = 5 percentage
    points). So score/100 is about the share of the pooled probability mass where the two CDFs agree
    within the tolerance. M, and so the score, is symmetric in its two Gaussians (exactly: the pair is
    put in a canonical order first); identical ones score 100. The thesis's 0th and 100th
    percentiles are dropped: at +-inf every pair of CDFs agrees, they carry no information.
    Percentiles within tolerance/2 of 0 or 1 always agree (F1 + F2 = 2 p), so the score's floor is 6
    at the default tolerance.
    """
    if not 0.0 <= tolerance <= 1.0:
        raise ValueError(f"tolerance is in CDF units, 0..1; got {tolerance}")
    m1, s1, m2, s2, shape = _pairs(mean_local, sigma_local, mean_fused, sigma_fused)
    score = _agreeing_percentiles(*_ordered(m1, s1, m2, s2), tolerance).reshape(shape)
    return score[()], (score >= threshold)[()]


def max_deviation_test(
    mean_local,
    sigma_local,
    mean_fused,
    sigma_fused,
    tolerance=MDT_TOLERANCE,
    threshold=MDT_THRESHOLD,
    tolerance_sigmas=0.0,
):
    """Maximum Deviation Test of thesis §3.2.4: (score 0..100, converged = score >= threshold).

    The thesis builds both CDFs, takes "values for the range of 0 to 100 percentiles", "computes the
    absolute errors on each percentile values" and scores +1 per percentile whose error is within
    the tolerance, "5 percent (deviation)". Here the percentiles are the 100 mid-bin levels
    p_k = (k + 0.5)/100 (the 0th and 100th of a Gaussian are infinite); the values are the quantiles
    q(p_k) = mean + sigma z_k, in the units of the estimate (metres of range, §3.2.2); percentile k
    agrees when |q_local(p_k) - q_fused(p_k)| <= tolerance |q_fused(p_k)|.

    Why relative to the fused value: a deviation in percent needs a reference value, and the thesis
    judges the local reading against the consensus ("the deviation of the local data with respect to
    the fused data", §3.2 step 6); its values are distances to the obstacle, so 5 % of the distance
    (1 m at 20 m) grows with range as LIDAR and prediction errors do. Relative to a sigma it would be
    scale-free in the readings' own spread, which "5 percent (deviation)" does not say. The error is
    linear in z (shift + z (sigma_l - sigma_f)) and the allowance too, so the agreeing percentiles form
    one run: a mean shift beyond the tolerance fails the median and at least half the percentiles.
    Not symmetric: the fused reading is the reference.

    `tolerance_sigmas` > 0 is a variant, not the thesis's test (design choice): the allowance is at least
    that many combined sigmas sqrt(sigma_l^2 + sigma_f^2), so that two honest readings closer than their
    spread agree at short range too, where 5 % of the distance is below it (README, "The Maximum
    Deviation Test": 2.5 makes 96 % of unbiased case-c pairs converge instead of 67 %, and a shift of 0.7
    combined sigmas, as desim reads Fig. 11, then converges).
    """
    if not 0.0 <= tolerance <= 1.0:
        raise ValueError(f"tolerance is a relative deviation, 0..1; got {tolerance}")
    if not 0.0 <= tolerance_sigmas < np.inf:
        raise ValueError(f"tolerance_sigmas is a number of combined sigmas, >= 0; got {tolerance_sigmas}")
    *pairs, shape = _pairs(mean_local, sigma_local, mean_fused, sigma_fused, check=False)  # checked there
    pairs = (np.ascontiguousarray(a) for a in pairs)  # one compiled signature (broadcasts have 0 strides)
    score = mdt_core.scores(*pairs, _Z_PERCENTILES, float(tolerance), float(tolerance_sigmas)).reshape(shape)
    return score[()], (score >= threshold)[()]


def _ks_statistic(m1, s1, m2, s2) -> np.ndarray:
    """sup_x |F1(x) - F2(x)| of two Gaussians in closed form: the sup sits where the densities cross."""
    gap = np.zeros_like(m1)
    for x in _density_crossings(m1, s1, m2, s2):
        gap = np.fmax(gap, np.abs(_cdf_gap(x, m1, s1, m2, s2)))  # fmax drops nan crossings
    return gap


def ks_test(mean_local, sigma_local, mean_fused, sigma_fused, threshold=KS_THRESHOLD):
    """Kolmogorov-Smirnov distance sup |F_local - F_fused| (thesis §3.2.4 [25]); converged if <= threshold."""
    m1, s1, m2, s2, shape = _pairs(mean_local, sigma_local, mean_fused, sigma_fused)
    statistic = _ks_statistic(*_ordered(m1, s1, m2, s2)).reshape(shape)
    return statistic[()], (statistic <= threshold)[()]


def _kl(m1, s1, m2, s2) -> np.ndarray:
    """KL(N1 || N2) = ln(s2/s1) + (s1^2 + (m1 - m2)^2) / (2 s2^2) - 1/2 (closed form for Gaussians)."""
    return np.log(s2) - np.log(s1) + (s1**2 + (m1 - m2) ** 2) / (2.0 * s2**2) - 0.5


def kl_divergence(mean_local, sigma_local, mean_fused, sigma_fused, threshold=KL_THRESHOLD, symmetric=False):
    """KL(local || fused) (thesis §3.2.4: P = local, Q = fused; asymmetric); converged if <= threshold.

    `symmetric=True` gives the mean of both directions, (KL(l||f) + KL(f||l)) / 2 (half the Jeffreys
    divergence), which equals KL for a pure mean shift, so the same threshold applies.
    """
    m1, s1, m2, s2, shape = _pairs(mean_local, sigma_local, mean_fused, sigma_fused)
    divergence = 0.5 * (_kl(m1, s1, m2, s2) + _kl(m2, s2, m1, s1)) if symmetric else _kl(m1, s1, m2, s2)
    divergence = divergence.reshape(shape)
    return divergence[()], (divergence <= threshold)[()]


def _kl_symmetric(mean_local, sigma_local, mean_fused, sigma_fused, threshold=KL_THRESHOLD):
    """`kl_divergence(..., symmetric=True)` under its own name for `compare`."""
    return kl_divergence(mean_local, sigma_local, mean_fused, sigma_fused, threshold, symmetric=True)


METHODS = {
    "mdt": max_deviation_test,
    "mdt_cdf": cdf_deviation_test,
    "ks": ks_test,
    "kl": kl_divergence,
    "kl_sym": _kl_symmetric,
}
AGREEMENT_SIGN = {
    "mdt": 1.0,
    "mdt_cdf": 1.0,
    "ks": -1.0,
    "kl": -1.0,
    "kl_sym": -1.0,
}  # +1: a higher statistic agrees more


def check_method(method: str) -> str:
    """`method` if it names a test, else a ValueError listing the allowed names."""
    if method not in METHODS:
        raise ValueError(f"unknown comparison method {method!r}; allowed: {', '.join(METHODS)}")
    return method


def compare(method: str, mean_local, sigma_local, mean_fused, sigma_fused, **options):
    """(statistic, converged) of the test named `method` (METHODS); options go to it."""
    return METHODS[check_method(method)](mean_local, sigma_local, mean_fused, sigma_fused, **options)
