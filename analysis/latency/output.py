"""What `desim latency` writes and prints: hops.csv, paths.csv, the two figures, the plain-text tables."""

import csv
from pathlib import Path

from analysis.latency.plots import plot_cdf, plot_stack

HOP_COLUMNS = (
    "hop",
    "from",
    "to",
    "model",
    "origin",
    "n_samples",
    "p50_ms",
    "p95_ms",
    "p99_ms",
    "max_ms",
    "mean_ms",
    "reference_max_ms",
)
PATH_COLUMNS = (
    "path",
    "nodes",
    "hops",
    "p50_ms",
    "p95_ms",
    "p99_ms",
    "max_ms",
    "mean_ms",
    "deadline_ms",
    "share_over_deadline",
    "dominant_hop",
    "dominant_share",
    "recorded_n",
    "recorded_p50_ms",
    "recorded_p99_ms",
    "recorded_max_ms",
    "recorded_share_over_deadline",
)


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list | tuple):
        return ">".join(value)
    return str(value)


def _write_csv(path: Path, columns, rows) -> None:
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row[c]) for c in columns])


def write_latency_report(result: dict, out_dir) -> dict[str, Path]:
    """Write hops.csv, paths.csv, latency_cdf.png and latency_stack.png; return {file name: path}."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {
        name: out_dir / name for name in ("hops.csv", "paths.csv", "latency_cdf.png", "latency_stack.png")
    }
    _write_csv(paths["hops.csv"], HOP_COLUMNS, result["hops"])
    _write_csv(paths["paths.csv"], PATH_COLUMNS, result["paths"])
    plot_cdf(paths["latency_cdf.png"], result)
    plot_stack(paths["latency_stack.png"], result)
    return paths


def format_latency_table(result: dict) -> str:
    """Plain-text per-hop and per-path tables (what `desim latency` prints)."""
    lines = [f"{'hop':<26}{'p50 ms':>9}{'p95 ms':>9}{'p99 ms':>9}{'max ms':>9}{'mean ms':>9}{'ref max':>9}"]
    for r in result["hops"]:
        ref = "" if r["reference_max_ms"] is None else f"{r['reference_max_ms']:.0f}"
        lines.append(
            f"{r['hop']:<26}{r['p50_ms']:>9.1f}{r['p95_ms']:>9.1f}{r['p99_ms']:>9.1f}"
            f"{r['max_ms']:>9.1f}{r['mean_ms']:>9.1f}{ref:>9}"
        )
    deadline_ms = result["deadline_s"] * 1e3
    lines.append("")
    lines.append(f"{'path':<46}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}{f'>{deadline_ms:g}ms':>9}  dominant")
    for r in result["paths"]:
        lines.append(
            f"{r['path']:<46}{r['p50_ms']:>9.1f}{r['p99_ms']:>9.1f}{r['max_ms']:>9.1f}"
            f"{r['share_over_deadline']:>9.3f}  {r['dominant_hop']}"
        )
    return "\n".join(lines)
