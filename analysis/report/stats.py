"""Spread over repetitions: mean, std, min, max and a 95 % confidence interval of the mean."""

import math

import numpy as np
from scipy import stats

CONFIDENCE = 0.95


def spread(values) -> dict[str, float]:
    """n, mean, std (ddof 1), min, max and ci95 (half-width, Student t) of the finite values."""
    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return {"n": 0, "mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan, "ci95": math.nan}
    std = float(x.std(ddof=1)) if n > 1 else math.nan
    ci = float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1) * std / math.sqrt(n)) if n > 1 else math.nan
    return {
        "n": n,
        "mean": float(x.mean()),
        "std": std,
        "min": float(x.min()),
        "max": float(x.max()),
        "ci95": ci,
    }


def fmt_number(value) -> str:
    """A short number: integers as they are, 1 decimal from 100, 2 from 1, else 3 significant digits."""
    if value is None or not math.isfinite(float(value)):
        return "n/a"
    value = float(value)
    if value.is_integer() and abs(value) < 1e12:
        return str(int(value))
    text = f"{value:.1f}" if abs(value) >= 100 else f"{value:.2f}" if abs(value) >= 1 else f"{value:.3g}"
    return text.rstrip("0").rstrip(".") if "." in text and "e" not in text else text


def fmt_spread(s: dict[str, float], kind: str = "std") -> str:
    """'mean ± std (min-max, n=N)', or 'mean ± ci95 (n=N)' with kind="ci"; one value alone when n = 1."""
    if s["n"] == 0:
        return "n/a"
    if s["n"] == 1:
        return fmt_number(s["mean"])
    if kind == "ci":
        return f"{fmt_number(s['mean'])} ± {fmt_number(s['ci95'])} (n={s['n']})"
    return (
        f"{fmt_number(s['mean'])} ± {fmt_number(s['std'])} "
        f"({fmt_number(s['min'])}-{fmt_number(s['max'])}, n={s['n']})"
    )


def wilson(successes: float, trials: float) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion (nan, nan) without trials."""
    if not trials or not math.isfinite(trials):
        return math.nan, math.nan
    z = stats.norm.ppf(0.5 + CONFIDENCE / 2)
    p, n = successes / trials, trials
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half
