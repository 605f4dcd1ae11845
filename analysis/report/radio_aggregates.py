"""The report's radio figures from a run's online aggregates (reception_counts, latency_histograms), for
runs whose output.receptions level did not record every reception (desim.net.reception_stats).

Same frames as analysis.report.aggregate computes from the full `messages` table: PDR by distance bin
(direct DSRC receptions), latency quantiles of delivered direct receptions per (cls, path, channel)
read from the histograms (linear within a bin, so within one bin's width, 4.7 %, of the exact value),
and end-to-end latency samples for the CDFs (bin midpoints repeated by their counts, thinned).
"""

from pathlib import Path

import numpy as np
import pandas as pd

from analysis.report.aggregate import DELIVERED, QUANTILES
from analysis.run_files import read_table
from desim.net.reception_stats import END_TO_END

COUNT_COLUMNS = ["cls", "path", "channel", "relay", "distance_lo_m", "outcome", "count"]
HISTOGRAM_COLUMNS = ["cls", "path", "channel", "relay", "hop", "lower_s", "upper_s", "count"]


def read_reception_counts(folder: str | Path) -> pd.DataFrame | None:
    return read_table(folder, "reception_counts", COUNT_COLUMNS)


def read_latency_histograms(folder: str | Path) -> pd.DataFrame | None:
    return read_table(folder, "latency_histograms", HISTOGRAM_COLUMNS)


def pdr_by_distance(counts: pd.DataFrame, bin_m: float) -> pd.DataFrame:
    """As aggregate.pdr_by_distance, from reception_counts (its bins must be `bin_m` wide)."""
    d = counts[
        (counts["path"] == "dsrc") & (counts["relay"].fillna("") == "") & counts["distance_lo_m"].notna()
    ]
    d = d.assign(
        ok=np.where(d["outcome"] == DELIVERED, d["count"], 0), bin=np.floor(d["distance_lo_m"] / bin_m)
    )
    g = d.groupby(["cls", "channel", "bin"])[["count", "ok"]].sum().reset_index()
    return pd.DataFrame(
        {
            "cls": g["cls"],
            "channel": g["channel"].astype(int),
            "distance_m": g["bin"].astype(int) * bin_m,
            "candidates": g["count"],
            "delivered": g["ok"],
            "pdr": g["ok"] / g["count"],
        }
    )


def end_to_end(histograms: pd.DataFrame) -> pd.DataFrame:
    """The end-to-end histogram rows of direct receptions."""
    return histograms[(histograms["hop"] == END_TO_END) & (histograms["relay"].fillna("") == "")]


def latency_quantiles(histograms: pd.DataFrame) -> pd.DataFrame:
    """As aggregate.latency_quantiles (count, p50/p95/p99 ms per cls, path, channel), from the histograms."""
    rows = []
    for (cls, path, channel), g in end_to_end(histograms).groupby(["cls", "path", "channel"]):
        g = g.groupby(["lower_s", "upper_s"], as_index=False)["count"].sum().sort_values("lower_s")
        total = int(g["count"].sum())
        if total:
            rows.append(
                {
                    "cls": cls,
                    "path": path,
                    "channel": int(channel),
                    "count": total,
                    **{q: 1e3 * binned_quantile_s(g, p) for q, p in QUANTILES.items()},
                }
            )
    return pd.DataFrame(rows)


def binned_quantile_s(bins: pd.DataFrame, q: float) -> float:
    """q-quantile of sorted histogram rows (lower_s, upper_s, count), linear within the bin."""
    counts = bins["count"].to_numpy(float)
    cum = np.cumsum(counts)
    rank = q * cum[-1]
    i = min(int(np.searchsorted(cum, rank, side="left")), len(counts) - 1)
    lo, hi = float(bins["lower_s"].iloc[i]), float(bins["upper_s"].iloc[i])
    if not np.isfinite(hi):
        return lo
    before = cum[i - 1] if i else 0.0
    return lo + (rank - before) / counts[i] * (hi - lo)


def histogram_samples(rows: pd.DataFrame, max_samples: int) -> np.ndarray:
    """At most `max_samples` values whose distribution is the histogram's (bin midpoints, the lower edge
    of the open last bin), evenly spaced in rank."""
    rows = rows.groupby(["lower_s", "upper_s"], as_index=False)["count"].sum().sort_values("lower_s")
    lo, hi = rows["lower_s"].to_numpy(float), rows["upper_s"].to_numpy(float)
    mid = np.where(np.isfinite(hi), 0.5 * (lo + hi), lo)
    counts = rows["count"].to_numpy(np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.empty(0)
    ranks = np.linspace(0, total - 1, min(total, max_samples)).astype(np.int64)
    return mid[np.searchsorted(np.cumsum(counts), ranks, side="right")]
