"""Contract every registered model must meet; `check_model(name)` raises AssertionError on a breach.

Checked: constructible with defaults; pickle round trip equal and giving equal outputs; output shapes;
same rng seed -> same outputs; path loss non-decreasing in distance (two_ray_interference only beyond
the critical distance 4 ht hr / lambda, past its last two-ray minimum [Sommer & Dressler 2011]: its
oscillation below is physical); fading mean 1 (Monte Carlo, 4 standard errors); reception monotone
in power and SINR; latency samples >= 0, consistent with `quantile_s`, and drawn in parts the same as
in one draw (callers draw ahead in blocks); fading gains come in a new
array (the medium writes into it). Optional declarations and fast paths agree with the general call:
a path loss declared `finite` never gives inf, a shadowing model's `sample_links_db` draws what
`sample_db` draws, a reception model's `min_power_dbm` decides as `received` without interference,
compiled forms (radio_models.compiled) give the general call's values (`agree`: bit for bit where
numpy's elementwise math is libm's, within ULPS in the last place where numpy dispatches it to AVX-512
kernels): a path loss's, a shadowing or fading model's (the same draws, the stream left where the
general call leaves it).
"""

import inspect
import pickle

import numpy as np

from radio_models import compiled
from radio_models.phy80211p import RATES_MBPS
from radio_models.registry import create, kind_of

N_MONTE_CARLO = 20_000
DISTANCES_M = np.geomspace(0.5, 3000.0, 240).reshape(12, 20)


ULPS = 16
"""How far a compiled form may be from the numpy form, in units in the last place: numpy runs log10,
exp, power... in AVX-512 (SVML-derived) kernels where the CPU has them, which differ from libm's (the
compiled forms' and numpy's elsewhere) in the last bits (measured here: up to ~1 in 20 values, 1-2 ulp);
a wrong formula is off by far more."""


def agree(a, b) -> bool:
    """Same shape, NaN and infinities where the other has them, finite values within ULPS ulp."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if np.array_equal(a, b, equal_nan=True):
        return True
    if a.dtype.kind != "f" or b.dtype.kind != "f":
        return False
    finite = np.isfinite(a)
    if not (
        np.array_equal(finite, np.isfinite(b)) and np.array_equal(a[~finite], b[~finite], equal_nan=True)
    ):
        return False
    x, y = a[finite], b[finite]
    return bool(np.all(np.abs(x - y) <= ULPS * np.spacing(np.maximum(np.abs(x), np.abs(y)))))


def _expect(ok, message: str) -> None:
    if not ok:
        raise AssertionError(message)


def _scene(n: int = 64) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g = np.random.default_rng(12345)
    return g.uniform(0.0, 1000.0, (n, 2)), g.uniform(0.0, 1000.0, (n, 2)), g.integers(0, 3, n)


def _outputs(model, seed: int) -> tuple[np.ndarray, ...]:
    """Outputs of the model on fixed inputs for an rng seeded with `seed`."""
    rng = np.random.default_rng(seed)
    kind = model.kind
    if kind == "pathloss":
        return (model.loss_db(DISTANCES_M),)
    if kind == "shadowing":
        tx, rx, blockers = _scene()
        if "blocker_count" in inspect.signature(model.sample_db).parameters:
            return (model.sample_db(tx, rx, rng, blocker_count=blockers),)
        return (model.sample_db(tx, rx, rng),)
    if kind == "fading":
        return model.sample_gain(DISTANCES_M, rng), model.m(DISTANCES_M)
    if kind == "reception":
        power, sinr = np.linspace(-120.0, -40.0, 33)[:, None], np.linspace(-5.0, 40.0, 46)[None, :]
        return tuple(model.received(power, sinr, rate) for rate in RATES_MBPS)
    samples = model.sample_s(1000, rng)
    return samples, model.quantile_s(np.linspace(0.0, 1.0, 21))


def _same(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True))


def _check_pathloss(model) -> None:
    loss = _outputs(model, 0)[0]
    _expect(loss.shape == DISTANCES_M.shape, f"{model.name}: loss_db shape {loss.shape} is not the input's")
    _expect(not np.isnan(loss).any(), f"{model.name}: loss_db gives NaN")
    if getattr(model, "finite", False):
        _expect(np.isfinite(loss).all(), f"{model.name}: declared finite but loss_db gives inf")
    _expect(model.loss_db(0.5) == model.loss_db(1.0), f"{model.name}: distances below 1 m are not clamped")
    d = DISTANCES_M.ravel()
    if model.name == "two_ray_interference":
        d = d[d >= 4.0 * model.tx_height_m * model.rx_height_m / model.wavelength_m]
    loss = model.loss_db(d)
    _expect(np.all(loss[1:] >= loss[:-1]), f"{model.name}: loss_db decreases with distance")
    if getattr(model, "compiled", None) is not None:
        d = np.concatenate((DISTANCES_M.ravel(), np.random.default_rng(5).uniform(0.0, 3000.0, 5000)))
        same = agree(compiled.loss_db(*model.compiled, d), model.loss_db(d))
        _expect(same, f"{model.name}: its compiled form differs from loss_db")


def _check_shadowing(model) -> None:
    value = _outputs(model, 0)[0]
    _expect(value.shape == (len(_scene()[0]),), f"{model.name}: sample_db shape {value.shape} != (n,)")
    _expect(np.isfinite(value).all(), f"{model.name}: sample_db not finite")
    if hasattr(model, "sample_links_db"):
        links = model.sample_links_db(len(_scene()[0]), np.random.default_rng(0))
        _expect(np.array_equal(links, value), f"{model.name}: sample_links_db differs from sample_db")
    if hasattr(model, "compiled"):
        rng, again = np.random.default_rng(4), np.random.default_rng(4)
        value = compiled.shadowing_db(*model.compiled, 300, compiled.stream(rng))
        same = agree(value, model.sample_links_db(300, again)) and rng.random() == again.random()
        _expect(same, f"{model.name}: its compiled form differs from sample_links_db")


def _check_fading(model) -> None:
    gain, m = _outputs(model, 0)
    _expect(gain.shape == m.shape == DISTANCES_M.shape, f"{model.name}: sample_gain or m has the wrong shape")
    _expect(np.all(gain >= 0.0), f"{model.name}: negative power gain")
    again = model.sample_gain(DISTANCES_M, np.random.default_rng(0))
    _expect(not np.shares_memory(gain, again), f"{model.name}: sample_gain does not return a new array")
    rng = np.random.default_rng(1)
    for d in (10.0, 100.0, 300.0, 1000.0):
        g = model.sample_gain(np.full(N_MONTE_CARLO, d), rng)
        tolerance = 4.0 * g.std() / np.sqrt(N_MONTE_CARLO) + 1e-12
        _expect(abs(g.mean() - 1.0) <= tolerance, f"{model.name}: mean gain {g.mean():.4f} != 1 at {d} m")
    if hasattr(model, "compiled"):
        for d in (DISTANCES_M.ravel(), DISTANCES_M[0, :3], np.zeros(0)):
            rng, again = np.random.default_rng(2), np.random.default_rng(2)
            gains = compiled.fading_gains(*model.compiled, d, compiled.stream(rng))
            same = agree(gains, model.sample_gain(d, again)) and rng.random() == again.random()
            _expect(same, f"{model.name}: its compiled form differs from sample_gain")


def _check_reception(model) -> None:
    for ok in _outputs(model, 0):
        _expect(ok.dtype == bool and ok.shape == (33, 46), f"{model.name}: received is not a (33, 46) bool")
        monotone = np.all(ok[1:, :] >= ok[:-1, :]) and np.all(ok[:, 1:] >= ok[:, :-1])
        _expect(monotone, f"{model.name}: more power or SINR loses a frame")
    if hasattr(model, "min_power_dbm"):
        power = np.random.default_rng(3).uniform(-120.0, -40.0, 2000)
        for noise_dbm in (-104.0, -99.0, -95.5):
            for rate in RATES_MBPS:
                alone = model.received(power, power - noise_dbm, rate)
                least = model.min_power_dbm(noise_dbm, rate)
                _expect(np.array_equal(alone, power >= least), f"{model.name}: min_power_dbm disagrees")


def _check_latency(model) -> None:
    samples, quantiles = _outputs(model, 0)
    _expect(samples.shape == (1000,), f"{model.name}: sample_s shape {samples.shape} != (1000,)")
    _expect(np.all(samples >= 0.0) and np.isfinite(samples).all(), f"{model.name}: latency < 0 or not finite")
    _expect(np.all(np.diff(quantiles) >= 0.0), f"{model.name}: quantile_s decreases in q")
    tolerance = 4.0 * np.sqrt(0.25 / len(samples))
    for q, x in zip(np.linspace(0.05, 0.95, 19), model.quantile_s(np.linspace(0.05, 0.95, 19)), strict=True):
        at_most, below = np.mean(samples <= x * (1 + 1e-12)), np.mean(samples < x * (1 - 1e-12))
        _expect(at_most >= q - tolerance and below <= q + tolerance, f"{model.name}: quantile_s({q:.2f}) off")
    rng = np.random.default_rng(5)
    parts = np.concatenate([model.sample_s(n, rng) for n in (1, 0, 7, 1, 300, 2)])
    whole = model.sample_s(311, np.random.default_rng(5))
    _expect(np.array_equal(parts, whole), f"{model.name}: draws in parts differ from one draw of them all")


_CHECKS = {
    "pathloss": _check_pathloss,
    "shadowing": _check_shadowing,
    "fading": _check_fading,
    "reception": _check_reception,
    "latency": _check_latency,
}


def check_model(name: str) -> None:
    """Run every contract check that applies to the registered model `name`."""
    model = create(name)
    _expect(kind_of(name) == model.kind, f"{name}: registered kind differs from the instance's")
    try:
        copy = pickle.loads(pickle.dumps(model))
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        raise AssertionError(f"{name}: not picklable ({exc})") from None
    _expect(copy == model, f"{name}: pickle round trip gives a different model")
    _expect(_same(_outputs(model, 7), _outputs(model, 7)), f"{name}: same seed gives different outputs")
    _expect(_same(_outputs(model, 7), _outputs(copy, 7)), f"{name}: pickled copy gives different outputs")
    _CHECKS[model.kind](model)
