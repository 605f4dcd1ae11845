"""The report's figures, each drawn from a reduced table and saved as PNG (analysis.plotting)."""

from pathlib import Path

import numpy as np
import pandas as pd

from analysis.plotting import new_figure, save_figure
from analysis.report.stats import wilson
from analysis.report.thesis import FIG21_MIN_AVS, FIG21_SHARE

SIZE_IN = (7.0, 4.2)
"""Width and height (inches) of a one-panel figure."""


def sensitivity(curves: dict[str, pd.DataFrame], path: Path) -> Path:
    """Fig. 21: share of FN events passed against interaction size, one line per group; bars: 95 % Wilson
    interval of the pooled share (with event counts), else the 95 % CI over runs."""
    fig = new_figure(*SIZE_IN)
    ax = fig.add_subplot()
    for label, t in curves.items():
        share = t["share"].to_numpy(float)
        if t["events"].notna().all():
            low, high = np.array([wilson(p, n) for p, n in zip(t["passed"], t["events"], strict=True)]).T
        else:
            ci = np.nan_to_num(t["run_ci95"].to_numpy(float))
            low, high = np.clip(share - ci, 0, 1), np.clip(share + ci, 0, 1)
        err = np.maximum(np.vstack((share - low, high - share)), 0.0)  # rounding at shares 0 and 1
        ax.errorbar(t["interaction_size"], share, yerr=err, marker="o", capsize=3, label=label)
    ax.axhline(FIG21_SHARE, color="grey", ls="--", lw=1, label=f"thesis: >= {FIG21_SHARE:.0%} ...")
    ax.axvline(FIG21_MIN_AVS, color="grey", ls=":", lw=1, label=f"... at >= {FIG21_MIN_AVS} AVs")
    ax.set(
        xlabel="AVs in the interaction: that saw the vehicle (seen_by_avs), else that contributed",
        ylabel="share of FN events resolved",
        ylim=(-0.03, 1.03),
        title="Interaction sensitivity (thesis Fig. 21)",
    )
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def success_over_time(curves: dict[str, pd.DataFrame], bin_s: float, path: Path) -> Path:
    fig = new_figure(*SIZE_IN)
    ax = fig.add_subplot()
    for label, t in curves.items():
        ax.step(t["t_s"] + bin_s / 2, t["share"], where="mid", marker=".", label=f"{label}")
    ax.set(
        xlabel=f"simulated time (s), {bin_s:g} s bins",
        ylabel="share of FN events passed",
        ylim=(-0.03, 1.03),
        title="FN success over time",
    )
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def pdr_distance(pdr: pd.DataFrame, bin_m: float, path: Path) -> Path:
    """PDR against distance per variant, one panel per (message class, channel), 95 % CI bands."""
    panels = list(pdr.groupby(["cls", "channel"], sort=True))
    fig = new_figure(6.0 * len(panels), 4.2)
    for i, ((cls, channel), g) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1)
        for variant, v in g.groupby("variant", sort=True):
            x = v["distance_m"].to_numpy(float) + bin_m / 2
            y, ci = v["pdr"].to_numpy(float), np.nan_to_num(v["ci95"].to_numpy(float))
            (line,) = ax.plot(x, y, marker=".", label=variant)
            ax.fill_between(
                x, np.clip(y - ci, 0, 1), np.clip(y + ci, 0, 1), color=line.get_color(), alpha=0.2
            )
        reach = g.loc[g["pdr"] > 0.005, "distance_m"]
        x_max = (float(reach.max()) if len(reach) else float(g["distance_m"].max())) + 3 * bin_m
        ax.set(
            xlabel="sender-receiver distance (m)",
            ylabel="packet delivery ratio",
            xlim=(0, x_max),
            ylim=(-0.03, 1.03),
            title=f"{cls} on channel {channel}",
        )
        ax.legend(fontsize=6, loc="upper right")
    return save_figure(fig, path)


def latency_cdfs(end_to_end: dict[str, np.ndarray], hops: dict[str, np.ndarray], path: Path) -> Path:
    """Empirical CDFs: generation-to-host latency per path/channel, and per recorded hop."""
    fig = new_figure(12.0, 4.4)
    for i, (title, curves) in enumerate((("end to end (messages)", end_to_end), ("per hop (latency)", hops))):
        ax = fig.add_subplot(1, 2, i + 1)
        for label, values_s in curves.items():
            x = np.sort(np.asarray(values_s, float) * 1e3)
            if x.size:
                ax.plot(x, np.arange(1, x.size + 1) / x.size, label=f"{label} (n={x.size})")
        ax.set(xscale="log", xlabel="latency (ms)", ylabel="CDF", ylim=(0, 1.01), title=title)
        ax.legend(fontsize=6, loc="lower right")
    return save_figure(fig, path)


def success_vs_parameter(key: str, t: pd.DataFrame, path: Path) -> Path:
    fig = new_figure(*SIZE_IN)
    ax = fig.add_subplot()
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in t["value"])
    x = t["value"].to_numpy(float) if numeric else np.arange(len(t))
    ax.errorbar(x, t["mean"], yerr=np.nan_to_num(t["ci95"].to_numpy(float)), marker="o", capsize=3)
    if not numeric:
        ax.set_xticks(x, [s[:28] for s in t["label"]], rotation=20, fontsize=7)
    ax.set(xlabel=key, ylabel="FN success % (mean, 95 % CI)", title=f"FN success against {key}")
    return save_figure(fig, path)
