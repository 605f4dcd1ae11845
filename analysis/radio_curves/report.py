"""What `desim radio` writes: radio_cch.csv, radio_sch.csv, airtime.csv, radio.png and a summary."""

import csv
from pathlib import Path

import numpy as np

from analysis.plotting import new_figure, save_figure
from analysis.radio_curves.airtime import airtimes
from analysis.radio_curves.curves import (
    CLOSED_FORM,
    build_channel,
    channel_curves,
    first_below,
    stays_below,
    threshold_dbm,
)
from desim.config import ChannelSection, ModelSpec, RadioSection
from radio_models import wave1609

LEVELS = (0.9, 0.5)
"""Reception probabilities whose first crossing `write_radio_report` reports."""
CURVE_COLUMNS = ("distance_m", "mean_rx_dbm", "reception_probability", "method", "monte_carlo_sigma")
AIRTIME_COLUMNS = ("cls", "channel", "objects", "payload_bytes", "mpdu_bytes", "rate_mbps", "airtime_us")


def _describe(spec: ModelSpec) -> str:
    params = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in spec.params.items())
    return f"{spec.type}({params})" if params else spec.type


def describe_channel(kind: str, cfg: ChannelSection) -> str:
    """One-line label: channel, frequency, rate, power and its four models."""
    ghz = wave1609.channel_frequency_hz(cfg.number) / 1e9
    blockage = ", NLOSv blockage (1 vehicle)" if cfg.vehicle_blockage else ""
    return (
        f"{kind.upper()} {cfg.number} ({ghz:.3f} GHz), {cfg.rate_mbps:g} Mb/s, {cfg.tx_power_dbm:g} dBm: "
        f"{_describe(cfg.pathloss)}, {_describe(cfg.shadowing)}, {_describe(cfg.fading)}, "
        f"{_describe(cfg.reception)}{blockage}"
    )


def _write_curve_csv(path: Path, curves: dict) -> None:
    sigma = curves.get("monte_carlo_sigma")
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CURVE_COLUMNS)
        for i, d in enumerate(curves["distance_m"]):
            writer.writerow(
                (
                    f"{d:g}",
                    f"{curves['mean_rx_dbm'][i]:.4f}",
                    f"{curves['reception_probability'][i]:.6f}",
                    curves["method"],
                    "" if sigma is None else f"{sigma[i]:.6f}",
                )
            )


def _write_airtime_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=AIRTIME_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if row[k] is None else row[k] for k in AIRTIME_COLUMNS})


def _wrap(text: str, width: int = 70) -> str:
    """Break a label at ', ' so each line stays within `width` characters."""
    lines, line = [], ""
    for part in text.split(", "):
        candidate = f"{line}, {part}" if line else part
        if line and len(candidate) > width:
            lines.append(line + ",")
            line = part
        else:
            line = candidate
    return "\n".join([*lines, line])


def _plot(path: Path, radio: RadioSection, curves: dict[str, dict], summary: dict) -> None:
    """radio.png: per channel (columns), reception probability (top) and mean received power (bottom)."""
    fig = new_figure(13.0, 9.0)
    axes = fig.subplots(2, 2, sharex=True)
    for col, kind in enumerate(("cch", "sch")):
        cfg = getattr(radio, kind)
        _plot_reception(axes[0, col], curves[kind], summary[kind], describe_channel(kind, cfg))
        _plot_power(axes[1, col], curves[kind], build_channel(cfg))
    fig.suptitle("DSRC channels: isolated-frame reception and mean received power against distance")
    save_figure(fig, path)


def _plot_reception(ax, c: dict, summary: dict, title: str) -> None:
    """Reception probability against distance, its Monte Carlo error band and the LEVELS' crossings."""
    d, p = c["distance_m"], c["reception_probability"]
    label = "closed form" if c["method"] == CLOSED_FORM else "Monte Carlo"
    ax.plot(d, p, color="C0", label=f"reception probability ({label})")
    if "monte_carlo_sigma" in c:
        s = c["monte_carlo_sigma"]
        ax.fill_between(d, p - 2 * s, p + 2 * s, color="C0", alpha=0.25, lw=0, label="+-2 standard errors")
    for level, style in zip(LEVELS, (":", "--"), strict=True):
        at = summary[f"below_{level:g}_m"]
        ax.axhline(level, color="grey", lw=0.8, ls=style)
        if at is not None:
            ax.axvline(at, color="grey", lw=0.8, ls=style, label=f"first P < {level:g} at {at:g} m")
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("reception probability (no interference)")
    ax.set_title(_wrap(title), fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)


def _plot_power(ax, c: dict, ch) -> None:
    """Mean received power against distance beside the sensitivity, SINR threshold and noise floor."""
    d = c["distance_m"]
    finite = np.isfinite(c["mean_rx_dbm"])
    ax.plot(d[finite], c["mean_rx_dbm"][finite], color="C1", label="mean received power (Pt - PL)")
    ax.axhline(ch.sensitivity_dbm, color="C3", ls="--", label=f"sensitivity {ch.sensitivity_dbm:g} dBm")
    threshold = threshold_dbm(ch)
    if threshold is not None and threshold > ch.sensitivity_dbm + 1e-9:
        ax.axhline(threshold, color="C2", ls="-.", label=f"noise + SINR threshold {threshold:.1f} dBm")
    ax.axhline(ch.noise_dbm, color="grey", ls=":", label=f"noise floor {ch.noise_dbm:.1f} dBm")
    if finite.any():
        low = min(float(c["mean_rx_dbm"][finite].min()), ch.noise_dbm) - 5.0
        ax.set_ylim(max(low, ch.noise_dbm - 40.0), float(c["mean_rx_dbm"][finite].max()) + 5.0)
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("mean received power (dBm)")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)


def write_radio_report(
    radio: RadioSection, out_dir: Path, max_distance_m: float = 1500.0, n_points: int = 151, seed: int = 1
) -> dict:
    """Write radio_cch.csv, radio_sch.csv, airtime.csv and radio.png into out_dir; return a summary.

    Summary: {"cch": {...}, "sch": {...}, "paths": {name: Path}}, each channel with its number,
    method, label (models), below_0.9_m / below_0.5_m: the first distance of the grid
    (0..max_distance_m, n_points) where the reception probability is below 0.9 / 0.5 (None: never),
    and stays_below_0.9_m / stays_below_0.5_m: the first from which it stays below (two-ray notches
    and Nakagami breakpoints can make it dip and recover).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    distances_m = np.linspace(0.0, max_distance_m, n_points)
    streams = np.random.SeedSequence(seed).spawn(2)
    curves, summary, paths = {}, {}, {}
    for kind, stream in zip(("cch", "sch"), streams, strict=True):
        cfg = getattr(radio, kind)
        c = curves[kind] = channel_curves(cfg, distances_m, np.random.default_rng(stream))
        summary[kind] = {
            "number": cfg.number,
            "method": c["method"],
            "label": describe_channel(kind, cfg),
        }
        for level in LEVELS:
            summary[kind][f"below_{level:g}_m"] = first_below(
                c["distance_m"], c["reception_probability"], level
            )
            summary[kind][f"stays_below_{level:g}_m"] = stays_below(
                c["distance_m"], c["reception_probability"], level
            )
        paths[f"radio_{kind}.csv"] = out_dir / f"radio_{kind}.csv"
        _write_curve_csv(paths[f"radio_{kind}.csv"], c)
    paths["airtime.csv"] = out_dir / "airtime.csv"
    _write_airtime_csv(paths["airtime.csv"], airtimes(radio))
    paths["radio.png"] = out_dir / "radio.png"
    _plot(paths["radio.png"], radio, curves, summary)
    summary["paths"] = paths
    return summary
