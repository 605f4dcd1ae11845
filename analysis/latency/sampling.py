"""Sampling a budget: N independent draws per hop, per-hop and per-path quantiles, deadline shares."""

import numpy as np

from analysis.latency.budget import Budget, Hop
from desim.kernel.rng import RngStreams

QUANTILES = {"p50_ms": 0.5, "p95_ms": 0.95, "p99_ms": 0.99}


def _stats_ms(values_s: np.ndarray) -> dict[str, float]:
    q = np.quantile(values_s, list(QUANTILES.values()))
    out = {k: float(v) * 1e3 for k, v in zip(QUANTILES, q, strict=True)}
    out["max_ms"] = float(values_s.max()) * 1e3
    out["mean_ms"] = float(values_s.mean()) * 1e3
    return out


def sample_hops(budget: Budget) -> dict[str, np.ndarray]:
    """N independent draws per hop, each hop from its own stream "latency.<hop>" of the seed."""
    streams = RngStreams(budget.seed)
    samples = {}
    for name, hop in budget.hops.items():
        values = np.asarray(
            hop.latency.build().sample_s(budget.interactions, streams.fresh(f"latency.{name}"))
        )
        samples[name] = values.astype(float).reshape(budget.interactions)
    return samples


def analyse(budget: Budget) -> dict:
    """Sample the budget: per-hop rows, per-path rows, and the arrays the report plots.

    Returns {"interactions", "deadline_s", "seed", "origin", "hops": [row], "paths": [row],
    "hop_samples_s": {hop: (N,)}, "path_totals_s": {path: (N,)},
    "contributions_ms": {path: {hop: mean ms}}, "recorded_totals_s": {path: array}}.
    Hop row: hop, from, to, model, origin, n_samples, p50/p95/p99/max/mean_ms, reference_max_ms.
    Path row: path, nodes, hops, p50/p95/p99/max/mean_ms, deadline_ms, share_over_deadline (delays >
    deadline), dominant_hop and its dominant_share of the mean, and recorded_* from a run (else None).
    """
    samples = sample_hops(budget)
    hop_rows = [_hop_row(name, hop, samples[name]) for name, hop in budget.hops.items()]
    path_rows, totals, contributions = [], {}, {}
    for path, nodes in budget.paths.items():
        names = budget.path_hops(path)
        totals[path] = np.sum([samples[h] for h in names], axis=0)
        contributions[path] = {h: float(samples[h].mean()) * 1e3 for h in names}
        row = _path_row(budget, path, nodes, totals[path], contributions[path])
        path_rows.append(row)
    return {
        "interactions": budget.interactions,
        "deadline_s": budget.deadline_s,
        "seed": budget.seed,
        "origin": budget.origin,
        "hops": hop_rows,
        "paths": path_rows,
        "hop_samples_s": samples,
        "path_totals_s": totals,
        "contributions_ms": contributions,
        "recorded_totals_s": dict(budget.recorded_totals_s),
    }


def _hop_row(name: str, hop: Hop, samples_s: np.ndarray) -> dict:
    """One row of hops.csv: the hop, its model and where it comes from, quantiles of its draws."""
    params = hop.latency.params
    return {
        "hop": name,
        "from": hop.src,
        "to": hop.dst,
        "model": hop.latency.type,
        "origin": hop.origin,
        "n_samples": len(params["samples_s"]) if hop.latency.type == "empirical" else None,
        **_stats_ms(samples_s),
        "reference_max_ms": None if hop.reference_max_s is None else hop.reference_max_s * 1e3,
    }


def _path_row(budget: Budget, path: str, nodes, total_s: np.ndarray, means_ms: dict[str, float]) -> dict:
    """One row of paths.csv: quantiles of the path's totals, the deadline share, the dominant hop."""
    names = list(means_ms)
    dominant = max(names, key=lambda h: means_ms[h])
    return {
        "path": path,
        "nodes": list(nodes),
        "hops": names,
        **_stats_ms(total_s),
        "deadline_ms": budget.deadline_s * 1e3,
        "share_over_deadline": float(np.mean(total_s > budget.deadline_s)),
        "dominant_hop": dominant,
        "dominant_share": means_ms[dominant] / sum(means_ms.values()) if sum(means_ms.values()) > 0 else None,
        **_recorded_stats(budget.recorded_totals_s.get(path), budget.deadline_s),
    }


def _recorded_stats(values_s, deadline_s: float) -> dict:
    if values_s is None or len(values_s) == 0:
        keys = ("recorded_n", "recorded_p50_ms", "recorded_p99_ms", "recorded_max_ms")
        return {**dict.fromkeys(keys), "recorded_share_over_deadline": None}
    values_s = np.asarray(values_s, dtype=float)
    return {
        "recorded_n": int(values_s.size),
        "recorded_p50_ms": float(np.quantile(values_s, 0.5)) * 1e3,
        "recorded_p99_ms": float(np.quantile(values_s, 0.99)) * 1e3,
        "recorded_max_ms": float(values_s.max()) * 1e3,
        "recorded_share_over_deadline": float(np.mean(values_s > deadline_s)),
    }
