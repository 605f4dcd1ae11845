"""`desim report DIR`: the report of a run folder, a sweep folder or a folder of them."""

from pathlib import Path

import pandas as pd

from analysis.report import sections
from analysis.report.collect import collect
from analysis.report.discover import discover
from analysis.report.document import Document
from desim.errors import ConfigError


def radio_variants(runs: pd.DataFrame) -> pd.Series:
    """Radio curves come from the runs with sharing (sharing does not change the radio) where there are
    any; labelled by scenario and grid point."""
    label = runs["scenario"] + runs["point_label"].map(lambda s: f" [{s}]" if s else "")
    use = runs["sharing"] if runs["sharing"].any() else pd.Series(True, index=runs.index)
    return label.where(use, None)


def write_report(folder: str | Path, out: str | Path | None = None) -> dict[str, Path]:
    """Write report.md, report.html and the PNG figures into `out` (default: the folder itself)."""
    folder = Path(folder)
    runs = discover(folder)
    out = Path(out) if out is not None else folder
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"report: cannot create --out {out}: {exc.strerror}") from None
    runs["radio_variant"] = radio_variants(runs)
    data = collect(runs, runs["radio_variant"])
    doc = Document(f"desim report: {folder.resolve().name}")
    sections.overview(doc, runs, folder, data)
    sections.thesis_tables(doc, runs)
    sections.interaction_sensitivity(doc, runs, data, out)
    sections.case_c(doc, runs)
    sections.baseline(doc, runs)
    sections.radio(doc, runs, runs[runs["radio_variant"].notna()], data, out)
    sections.latency_cdfs(doc, data, out)
    sections.success_over_time(doc, data, out)
    sections.top_view(doc, data, out)
    if (folder / "summary.json").is_file():
        _replay(doc, folder, out)
    paths = doc.write(out)
    paths.update({b[1].stem: out / b[1].name for b in doc.blocks if b[0] == "figure"})
    return paths


def _replay(doc: Document, folder: Path, out: Path) -> None:
    """One run: its replay (desim view) beside the report, linked; written last, once every table read."""
    doc.heading("Replay")
    if not (folder / "positions.parquet").is_file():
        doc.missing("Replay", "no positions table")
        return
    from analysis.replay import write_view

    view = write_view(folder, out / "view.html")
    doc.link(view.name, "Replay of this run in the browser (view.html, as desim view writes it)")
