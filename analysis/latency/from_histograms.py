"""Hop latencies of a run that did not record every receiver's hops (output.receptions "sample" or
"none"), read from its latency_histograms table (desim.net.reception_stats).

A hop the latency table has no row of (per-receiver hops at level "none") gets samples drawn from its
histogram: bin midpoints (the lower edge of the open last bin), evenly spaced in rank, at most
MAX_SAMPLES per hop, so an `empirical` model of them has the histogram's distribution within one bin.
"""

from pathlib import Path

import pandas as pd

from analysis.report.radio_aggregates import histogram_samples
from analysis.run_files import read_table
from desim.net.reception_stats import END_TO_END

MAX_SAMPLES = 20_000
"""Samples per hop drawn from a histogram (our choice: quantiles to 1/20,000 in rank)."""
COLUMNS = ["cls", "path", "hop", "lower_s", "upper_s", "count"]


def missing_hop_rows(run_dir: Path, cls: str | None, recorded: pd.DataFrame) -> pd.DataFrame:
    """latency-table-like rows (msg_id -1, receiver "hist") for every (path, hop) of the histograms that
    `recorded` (the latency table's rows) lacks; empty if the run has no histograms."""
    hist = read_table(run_dir, "latency_histograms", COLUMNS)
    if hist is None:
        return recorded.iloc[:0]
    hist = hist[hist["hop"] != END_TO_END]
    if cls is not None:
        hist = hist[hist["cls"] == cls]
    have = set(zip(recorded["path"], recorded["hop"], strict=True))
    parts = []
    for (path, hop), rows in hist.groupby(["path", "hop"], sort=False):
        if (path, hop) in have:
            continue
        samples = histogram_samples(rows, MAX_SAMPLES)
        parts.append(
            pd.DataFrame({"msg_id": -1, "path": path, "receiver": "hist", "hop": hop, "latency_s": samples})
        )
    return pd.concat(parts, ignore_index=True) if parts else recorded.iloc[:0]
