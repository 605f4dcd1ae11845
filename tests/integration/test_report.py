"""`desim report` on real runs: a small sweep (sharing on/off x 2 repetitions), a radio sweep, a folder of
both and a single run folder; every section, table and figure is there, the HTML is self-contained.
A file of a real run or sweep folder that is corrupt is a one-line error naming it (Python and CLI)."""

import json
import re

import pyarrow.parquet as pq
import pytest

from desim.experiment.executors import run_sweep
from tests.conftest import ROOT

SHORT = ["simulation.duration_s=30", "demand.vehicles=12", "demand.depart_window_s=10"]
BASELINE_SWEEP = f"""
[sweep]
scenario = "intersection/setting1"
repetitions = 2
seed = 3
set = {json.dumps(SHORT)}

[grid]
"fusion.enabled" = [true, false]
"""
RADIO_SWEEP = f"""
[sweep]
scenario = "lane_change/setting1"
repetitions = 1
seed = 3
set = {json.dumps(SHORT)}

[grid]
"radio.sch.tx_power_dbm" = [10, 23]
"""
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SECTIONS = (
    "## Thesis comparison (Tables 2-4)",
    "## Interaction sensitivity (Fig. 21)",
    "## Baseline: with sharing vs without",
    "## Radio: PDR, channel busy ratio, latency",
    "### FN success against the swept parameters",
    "## Latency CDFs",
    "## FN success over time",
    "## Snapshot of one interaction",
)
FIGURES = ("interaction_sensitivity", "pdr_distance", "latency_cdf", "success_over_time", "snapshot")


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """runs/<baseline>/ and runs/<radio>/: two real sweeps in one collection folder."""
    root = tmp_path_factory.mktemp("report")
    collection = root / "collection"
    for name, text in (("baseline", BASELINE_SWEEP), ("radio", RADIO_SWEEP)):
        path = root / f"{name}.toml"
        path.write_text(text)
        run_sweep(path, collection / name, executor="serial", progress=False)
    return collection


def table_after(md: str, heading: str) -> str:
    """The first markdown table after `heading`."""
    lines = md.split(heading, 1)[1].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    return "\n".join(lines[start:end])


def row(table: str, name: str) -> list[str]:
    line = next(line for line in table.splitlines() if line.startswith(f"| {name} |"))
    return [c.strip() for c in line.strip("|").split("|")]


def check_figures(out, names) -> None:
    for name in names:
        data = (out / f"{name}.png").read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 5_000, name


def check_html(out, n_figures: int) -> str:
    html = (out / "report.html").read_text()
    assert not re.search(r"https?://", html)  # no resource (or anything else) from the network
    assert not re.search(r"<(script|link|iframe)\b", html)
    assert len(re.findall(r'<img [^>]*src="data:image/png;base64,', html)) == n_figures
    return html


def test_report_of_a_sweep_has_every_section_table_and_figure(sweeps, cli):
    out = sweeps / "baseline"
    status, stdout, stderr = cli("report", out)
    assert status == 0, stderr
    assert "report.md" in stdout and "report.html" in stdout
    md = (out / "report.md").read_text()
    for heading in SECTIONS:
        assert heading in md
    table2 = table_after(md, "### Table 2 (setting 1)")
    assert row(table2, "parameter")[1:] == ["thesis intersection (experiment 2)", "desim intersection"]
    assert row(table2, "simulation steps")[1] == "14000"
    assert row(table2, "methodology failed")[1] == "6.2"
    assert row(table2, "methodology passed")[1] == "97.5"
    assert row(table2, "success %")[1] == "94.02"
    assert row(table2, "overestimate %")[1] == "4.3"
    assert row(table2, "simulation steps")[2] == "300 ± 0 (300-300, n=2)"  # 30 s at 0.1 s, 2 repetitions
    assert "n=2" in row(table2, "success %")[2]
    sensitivity = table_after(md, "## Interaction sensitivity (Fig. 21)")
    assert "| intersection (experiment 2) | " in sensitivity
    baseline = table_after(md, "## Baseline: with sharing vs without")
    for metric in ("collisions", "conflicts (TTC < threshold)", "min TTC (s)", "FN events", "success %"):
        assert row(baseline, metric)[-1] == "2"  # two pairs
    assert all("n=2" in cell for cell in row(baseline, "collisions")[1:4])  # on, off, paired difference
    assert "| intersection/setting1 | bsm | dsrc | 178 |" in md
    assert "cbr_cch_mean" in md
    assert "FN success against a swept parameter: not available in this run" in md  # only fusion.enabled
    check_figures(out, FIGURES)
    check_html(out, len(FIGURES))


def test_report_of_a_folder_of_sweeps_compares_parameters_and_experiments(sweeps, cli, tmp_path):
    status, _, stderr = cli("report", sweeps, "--out", tmp_path / "rep")
    assert status == 0, stderr
    out = tmp_path / "rep"
    md = (out / "report.md").read_text()
    assert "not available" not in md
    table2 = table_after(md, "### Table 2 (setting 1)")
    header = row(table2, "parameter")[1:]
    assert header == [
        "thesis lane change (experiment 1)",
        "desim lane change [radio.sch.tx_power_dbm=10]",
        "desim lane change [radio.sch.tx_power_dbm=23]",
        "thesis intersection (experiment 2)",
        "desim intersection",
    ]
    assert [row(table2, "success %")[i] for i in (1, 4)] == ["93.5", "94.02"]
    assert [row(table2, "methodology passed")[i] for i in (1, 4)] == ["122", "97.5"]
    assert [row(table2, "methodology failed")[i] for i in (1, 4)] == ["8.4", "6.2"]
    assert [row(table2, "overestimate %")[i] for i in (1, 4)] == ["3.8", "4.3"]
    param = table_after(
        md, "Sweep radio: FN success % of the runs with sharing per value of radio.sch.tx_power_dbm"
    )
    assert [row(param, v)[2] for v in ("10", "23")] == ["1", "1"]
    figures = (*FIGURES, "success_vs_radio_radio_sch_tx_power_dbm")
    check_figures(out, figures)
    check_html(out, len(figures))
    assert not (sweeps / "report.md").exists()  # --out given: nothing written into the folder


def test_report_of_a_single_run(sweeps, cli, tmp_path):
    run = next(p for p in sorted((sweeps / "radio" / "runs").iterdir()) if (p / "summary.json").is_file())
    status, _, stderr = cli("report", run, "--out", tmp_path)
    assert status == 0, stderr
    md = (tmp_path / "report.md").read_text()
    assert "1 runs read from" in md and "tables found: messages in 1, latency in 1, detections in 1" in md
    table2 = table_after(md, "### Table 2 (setting 1)")
    assert row(table2, "success %")[1] == "93.5"
    assert "Baseline comparison: not available in this run" in md
    assert "FN success against a swept parameter: not available in this run" in md
    assert "Top view of one FN event" in md  # the run's positions table places every vehicle
    assert "](view.html)" in md and (tmp_path / "view.html").is_file()  # the replay, linked
    check_figures(tmp_path, FIGURES)
    check_html(tmp_path, len(FIGURES))


def test_report_without_optional_tables_says_so(sweeps, cli, tmp_path):
    """A run folder with only summary.json: the sections say what is missing instead of failing."""
    run = next(p for p in sorted((sweeps / "baseline" / "runs").iterdir()) if (p / "summary.json").is_file())
    bare = tmp_path / "bare"
    bare.mkdir()
    (bare / "summary.json").write_text((run / "summary.json").read_text())
    status, _, stderr = cli("report", bare)
    assert status == 0, stderr
    md = (bare / "report.md").read_text()
    assert 'summary["interaction_sensitivity"]' in md  # Fig. 21 falls back to the summary's shares
    for what in (
        "PDR against distance",
        "Latency quantiles",
        "Latency CDFs",
        "FN success over time",
        "Snapshot",
    ):
        assert f"{what}: not available in this run" in md
    check_figures(bare, ["interaction_sensitivity"])


@pytest.mark.parametrize("make", ["missing", "empty", "file"])
def test_bad_report_folder_is_one_line_and_exit_2(cli, tmp_path, make):
    target = tmp_path / "x"
    if make == "empty":
        target.mkdir()
    elif make == "file":
        target.write_text("not a folder")
    status, stdout, stderr = cli("report", target)
    assert status == 2 and stdout == ""
    assert stderr.startswith("desim: error: report: ") and stderr.count("\n") == 1
    assert not (tmp_path / "x" / "report.md").exists() if make == "empty" else True


def test_the_thesis_sweeps_load_and_pair_sharing_with_the_baseline():
    from desim.experiment.sweep import expand, load_sweep

    files = sorted((ROOT / "scenarios/thesis/sweeps").glob("*.toml"))
    assert [f.stem for f in files] == [
        f"{e}_setting{s}" for e in ("intersection", "lane_change") for s in (1, 2, 3)
    ]
    for path in files:
        sweep = load_sweep(path)
        runs = expand(sweep)
        assert sweep.repetitions == 10 and len(runs) == 20
        assert sweep.scenario == ROOT / "scenarios" / f"{path.stem.replace('_setting', '/setting')}.toml"
        by_rep = {}
        for r in runs:
            by_rep.setdefault(r.repetition, set()).add((r.seed, r.config.fusion.enabled))
        assert all(
            len({seed for seed, _ in v}) == 1 and {e for _, e in v} == {True, False} for v in by_rep.values()
        )


def test_report_of_a_relative_folder(sweeps, cli, tmp_path, monkeypatch):
    """`desim report runs/x` from the folder above: figures land in and embed from runs/x itself."""
    import shutil

    shutil.copytree(sweeps / "baseline", tmp_path / "runs" / "baseline")
    monkeypatch.chdir(tmp_path)
    status, _, stderr = cli("report", "runs/baseline")
    assert status == 0, stderr
    out = tmp_path / "runs" / "baseline"
    check_figures(out, FIGURES)
    check_html(out, len(FIGURES))


# -- unreadable files: one line naming the file, from the Python function and the CLI (exit 2) ---------


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    """One short real run folder with graded FN events: lane change setting 1, 12 vehicles, 30 s."""
    from desim.config import load_scenario
    from desim.experiment.run import run_one

    config, _ = load_scenario("lane_change/setting1", [*SHORT, "simulation.seed=3"])
    folder = tmp_path_factory.mktemp("real") / "run"
    run_one(config, folder)
    return folder


def text(content: str):
    return lambda path: path.write_text(content)


def garbage(path):
    path.write_bytes(b"this is not a Parquet file\n" * 4)


def truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def drop(column: str):
    def corrupt(path):
        table = pq.read_table(path)
        pq.write_table(table.drop_columns([column]), path)

    return corrupt


NOT_PARQUET = "not a readable Parquet table"
CORRUPTIONS = {
    "summary-truncated": ("summary.json", text('{"scenario": "lane_change/setting1", '), "invalid JSON"),
    "summary-list": ("summary.json", text("[]\n"), "expected a JSON object"),
    "summary-no-seed": ("summary.json", text('{"scenario": "lane_change/setting1"}'), "no seed"),
    "config-syntax": ("config.resolved.toml", text("[fusion\nwindow_s = 1.5\n"), "TOML syntax error"),
    "config-type": ("config.resolved.toml", text("[fusion]\nwindow_s = 'long'\n"), "fusion.window_s"),
    "messages-garbage": ("messages.parquet", garbage, NOT_PARQUET),
    "messages-column": ("messages.parquet", drop("outcome"), "missing columns outcome"),
    "detections-truncated": ("detections.parquet", truncate, NOT_PARQUET),
    "detections-column": ("detections.parquet", drop("verdict"), "missing columns verdict"),
    "latency-garbage": ("latency.parquet", garbage, NOT_PARQUET),
    "latency-column": ("latency.parquet", drop("hop"), "missing columns hop"),
    "positions-truncated": ("positions.parquet", truncate, NOT_PARQUET),
    "positions-column": ("positions.parquet", drop("x_m"), "missing columns x_m"),
    "vehicles-garbage": ("vehicles.parquet", garbage, NOT_PARQUET),
}


def corrupted_copy(source, tmp_path, name: str, corrupt):
    """A copy of the folder `source` with its file `name` corrupted; returns (copy, corrupted file)."""
    import shutil

    folder = tmp_path / "corrupt"
    shutil.copytree(source, folder)
    corrupt(folder / name)
    return folder, folder / name


def check_one_line_error(cli, call, command: list, file, expected: str) -> None:
    """The Python call raises a one-line ConfigError naming `file`; the CLI prints it alone and exits 2."""
    from desim.errors import ConfigError

    with pytest.raises(ConfigError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{file}: ") and expected in message, message
    status, stdout, stderr = cli(*command)
    assert (status, stdout, stderr) == (2, "", f"desim: error: {message}\n")


def test_the_real_run_reads_every_file_the_corruptions_break(real_run, tmp_path):
    from analysis.report import write_report

    write_report(real_run, tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "not available" not in md.split("## Baseline")[0] and "Top view of one FN event" in md
    for name, *_ in CORRUPTIONS.values():
        assert (real_run / name).is_file()


@pytest.mark.parametrize("case", CORRUPTIONS)
def test_an_unreadable_run_file_is_one_line_naming_it(real_run, cli, tmp_path, case):
    from analysis.report import write_report

    name, corrupt, expected = CORRUPTIONS[case]
    folder, file = corrupted_copy(real_run, tmp_path, name, corrupt)
    out = tmp_path / "out"
    command = ["report", folder, "--out", out]
    check_one_line_error(cli, lambda: write_report(folder, out), command, file, expected)
    assert not (out / "report.md").exists()


@pytest.mark.parametrize("case", ["latency-garbage", "latency-column"])
def test_desim_latency_of_an_unreadable_run_is_one_line_naming_it(real_run, cli, tmp_path, case):
    from analysis.latency import load_budget

    name, corrupt, expected = CORRUPTIONS[case]
    folder, file = corrupted_copy(real_run, tmp_path, name, corrupt)
    command = ["latency", folder, "--out", tmp_path / "out"]
    check_one_line_error(cli, lambda: load_budget(folder), command, file, expected)


SWEEP_CORRUPTIONS = {
    "runs-garbage": ("runs.parquet", garbage, NOT_PARQUET),
    "runs-column": ("runs.parquet", drop("run_id"), "missing columns run_id"),
    "sweep-syntax": ("sweep.resolved.toml", text("[grid\n"), "TOML syntax error"),
    "run-summary": ("runs/{run}/summary.json", text("{"), "invalid JSON"),
    "run-detections": ("runs/{run}/detections.parquet", truncate, NOT_PARQUET),
}


@pytest.mark.parametrize("case", SWEEP_CORRUPTIONS)
def test_an_unreadable_sweep_file_is_one_line_naming_it(sweeps, cli, tmp_path, case):
    from analysis.report import write_report

    name, corrupt, expected = SWEEP_CORRUPTIONS[case]
    run = sorted(p.name for p in (sweeps / "radio" / "runs").iterdir())[0]
    folder, file = corrupted_copy(sweeps / "radio", tmp_path, name.format(run=run), corrupt)
    out = tmp_path / "out"
    command = ["report", folder, "--out", out]
    check_one_line_error(cli, lambda: write_report(folder, out), command, file, expected)
