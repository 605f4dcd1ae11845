"""The latency figures: end-to-end CDF per path, and each hop's mean contribution per path."""

from pathlib import Path

import numpy as np

from analysis.plotting import new_figure, save_figure


def plot_cdf(path: Path, result: dict) -> None:
    """Empirical CDF of each path's end-to-end delay (model draws; dashed: recorded), the deadline."""
    fig = new_figure(9.0, 5.5)
    ax = fig.subplots()
    for i, (name, total) in enumerate(result["path_totals_s"].items()):
        x = np.sort(total) * 1e3
        y = np.arange(1, x.size + 1) / x.size
        ax.step(x, y, where="post", color=f"C{i % 10}", label=f"{name} (model, N={x.size})")
        recorded = result["recorded_totals_s"].get(name)
        if recorded is not None and len(recorded):
            xr = np.sort(np.asarray(recorded)) * 1e3
            yr = np.arange(1, xr.size + 1) / xr.size
            ax.step(xr, yr, where="post", color=f"C{i % 10}", ls="--", label=f"{name} (recorded)")
    deadline_ms = result["deadline_s"] * 1e3
    ax.axvline(deadline_ms, color="k", ls=":", label=f"deadline {deadline_ms:g} ms")
    ax.set_xlabel("end-to-end latency (ms)")
    ax.set_ylabel("share of interactions")
    ax.set_ylim(0.0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("End-to-end latency per path")
    save_figure(fig, path)


def plot_stack(path: Path, result: dict) -> None:
    """One horizontal bar per path, stacked by each hop's mean contribution (ms), the deadline."""
    from matplotlib import colormaps

    contributions = result["contributions_ms"]
    hop_names = list(dict.fromkeys(h for c in contributions.values() for h in c))
    fig = new_figure(10.0, 1.2 + 0.6 * max(len(contributions), 1))
    ax = fig.subplots()
    cmap = colormaps["tab20"]
    colors = {h: cmap(i % 20) for i, h in enumerate(hop_names)}
    labelled: set[str] = set()
    for y, means in enumerate(contributions.values()):
        left = 0.0
        for hop, mean_ms in means.items():
            label = hop if hop not in labelled else None
            labelled.add(hop)
            ax.barh(y, mean_ms, left=left, color=colors[hop], edgecolor="white", label=label)
            left += mean_ms
    deadline_ms = result["deadline_s"] * 1e3
    ax.axvline(deadline_ms, color="k", ls=":", label=f"deadline {deadline_ms:g} ms")
    ax.set_yticks(range(len(contributions)), list(contributions), fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("mean contribution (ms)")
    ax.set_title("Mean latency contribution of each hop per path")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    save_figure(fig, path)
