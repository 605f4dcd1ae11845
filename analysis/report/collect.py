"""One pass over the runs' Parquet tables: what each report section needs, reduced per run."""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.report import aggregate, radio_aggregates
from analysis.report.readers import read_detections, read_hops, read_receptions, read_transmissions
from analysis.run_files import config_value, read_run_config
from desim.net.reception_stats import DISTANCE_BIN_M

PDR_BIN_M = DISTANCE_BIN_M
MAX_SAMPLES_PER_RUN = 5_000
"""Latency samples kept per run and curve for the CDFs (an even stride through the delivered ones)."""
RUN_COLUMNS = ["run_id", "folder", "source", "variant", "experiment", "setting", "point_label", "sharing"]


@dataclass
class Collected:
    detections: list[pd.DataFrame] = field(default_factory=list)
    pdr: list[pd.DataFrame] = field(default_factory=list)
    latency: list[pd.DataFrame] = field(default_factory=list)
    end_to_end: dict[str, list[np.ndarray]] = field(default_factory=dict)
    hops: dict[str, list[np.ndarray]] = field(default_factory=dict)
    runs_with: dict[str, int] = field(
        default_factory=lambda: dict.fromkeys(("messages", "latency", "detections"), 0)
    )

    def frame(self, name: str) -> pd.DataFrame:
        parts = [p for p in getattr(self, name) if not p.empty]
        return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def collect(runs: pd.DataFrame, radio_variant: pd.Series) -> Collected:
    """Read every run once; `radio_variant` (aligned with runs) labels its radio curves, None to skip."""
    out = Collected()
    for i, run in runs.iterrows():
        folder = Path(run["folder"])
        tags = {c: run[c] for c in RUN_COLUMNS}
        detections = read_detections(folder)
        if detections is not None:
            out.runs_with["detections"] += 1
            out.detections.append(detections.assign(run=run["run_id"], **tags))
        variant = radio_variant.loc[i]
        if _all_receptions(folder):
            rx = read_receptions(folder)
            if rx is not None:
                out.runs_with["messages"] += 1
                if variant is not None:
                    _radio(out, rx, variant, run["run_id"])
        elif _radio_from_aggregates(out, folder, variant, run["run_id"]):
            out.runs_with["messages"] += 1
        _hops(out, folder, variant is not None)
    return out


def _all_receptions(folder: Path) -> bool:
    """Whether the run recorded every reception (output.receptions "all"), or has no
    aggregates to read instead (a run of an earlier desim)."""
    config, path = read_run_config(folder)
    level = config_value(config, "output.receptions", path)
    return level == "all" or not (folder / "reception_counts.parquet").exists()


def _radio_from_aggregates(out: Collected, folder: Path, variant: str | None, run_id: str) -> bool:
    """The radio frames of a run from its online aggregates; False if it has none."""
    counts = radio_aggregates.read_reception_counts(folder)
    histograms = radio_aggregates.read_latency_histograms(folder)
    if counts is None or histograms is None:
        return False
    if variant is None:
        return True
    out.pdr.append(radio_aggregates.pdr_by_distance(counts, PDR_BIN_M).assign(variant=variant, run=run_id))
    quantiles = radio_aggregates.latency_quantiles(histograms)
    out.latency.append(quantiles.assign(variant=variant, run=run_id))
    for (cls, path, channel), g in radio_aggregates.end_to_end(histograms).groupby(
        ["cls", "path", "channel"]
    ):
        label = f"{cls} {path}" + (f" ch {channel}" if path == "dsrc" else "")
        samples = radio_aggregates.histogram_samples(g, MAX_SAMPLES_PER_RUN)
        out.end_to_end.setdefault(label, []).append(samples)
    return True


def _radio(out: Collected, rx: pd.DataFrame, variant: str, run_id: str) -> None:
    pdr = aggregate.pdr_by_distance(rx, PDR_BIN_M)
    out.pdr.append(pdr.assign(variant=variant, run=run_id))
    out.latency.append(aggregate.latency_quantiles(rx).assign(variant=variant, run=run_id))
    delivered = rx[rx["outcome"] == aggregate.DELIVERED]
    for (cls, path, channel), g in delivered.groupby(["cls", "path", "channel"]):
        label = f"{cls} {path}" + (f" ch {channel}" if path == "dsrc" else "")
        out.end_to_end.setdefault(label, []).append(_thin(g["latency_s"].to_numpy(float)))


def _hops(out: Collected, folder: Path, keep: bool) -> None:
    hops = read_hops(folder)
    if hops is None:
        return
    out.runs_with["latency"] += 1
    if not keep:
        return
    tx = read_transmissions(folder)
    if tx is not None:
        channel = tx[tx["relay"].fillna("") == ""].drop_duplicates("msg_id").set_index("msg_id")["channel"]
        hops = hops.assign(channel=hops["msg_id"].map(channel))
    else:
        hops = hops.assign(channel=np.nan)
    for (path, channel, hop), g in hops.groupby(["path", "channel", "hop"], dropna=False):
        where = f"ch {int(channel)}" if path == "dsrc" and pd.notna(channel) else path
        out.hops.setdefault(f"{where}: {hop}", []).append(_thin(g["latency_s"].to_numpy(float)))


def _thin(values: np.ndarray) -> np.ndarray:
    values = values[np.isfinite(values)]
    step = max(1, int(np.ceil(values.size / MAX_SAMPLES_PER_RUN)))
    return values[::step]
