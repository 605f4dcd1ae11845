"""Bad input: exit status 2, one line naming the field or file, no traceback, no run folder left."""

import gzip
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.conftest import ROOT

LANE1 = ROOT / "scenarios/lane_change/setting1.toml"
INTERSECTION_NET = ROOT / "scenarios/intersection/intersection.net.xml"


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def sumocfg(folder: Path, net: Path, routes: Path | None = None, step: str = "0.1") -> Path:
    route = f'<route-files value="{routes}"/>' if routes else ""
    return write(
        folder / "byo.sumocfg",
        f'<configuration><input><net-file value="{net}"/>{route}</input>'
        f'<time><step-length value="{step}"/></time></configuration>',
    )


def cases(tmp: Path) -> dict[str, tuple[list[str], str]]:
    """name -> (desim arguments, text the one-line message must contain)."""
    base = LANE1.read_text()
    garbage_net = write(tmp / "garbage.net.xml", "<net><edge id='x'><lane></net>")
    unreachable = write(
        tmp / "unreachable.rou.xml",
        '<routes><vType id="t"/><trip id="bad" type="t" depart="5" from="we_out" to="we_in"/></routes>',
    )
    mid_run = tmp / "midrun"
    mid_run.mkdir()
    return {
        "unknown key": (
            [write(tmp / "a.toml", base + "\n[output]\nno_such_key = 3\n")],
            "output.no_such_key: unknown key",
        ),
        "unknown section": ([write(tmp / "b.toml", base + "\n[radi0]\nx = 1\n")], "radi0: unknown key"),
        "wrong type": ([LANE1, "--set", "simulation.duration_s=long"], "simulation.duration_s"),
        "out-of-range share": ([LANE1, "--set", "roles.av_share=1.5"], "roles.av_share"),
        "shares over 1": ([LANE1, "--set", "roles.connected_share=0.9"], "av_share + connected_share"),
        "missing key": (
            [write(tmp / "c.toml", "[scenario]\nname = 'x'\n")],
            "scenario.sumo_config: required",
        ),
        "toml syntax": ([write(tmp / "d.toml", "[scenario\nname=")], "TOML syntax error"),
        "missing file": ([tmp / "nope.toml"], "file not found"),
        "unknown scenario": (["no_such_scenario"], "unknown scenario 'no_such_scenario'"),
        "malformed --set": ([LANE1, "--set", "roles.av_share"], "expected dotted.key=value"),
        "--set unknown key": ([LANE1, "--set", "not.a.key=1"], "not: unknown key"),
        "bad --seed": ([LANE1, "--seed", "-4"], "--seed"),
        "bad --duration": ([LANE1, "--duration", "0"], "--duration"),
        "missing sumo config": (
            [write(tmp / "e.toml", "[scenario]\nname='x'\nsumo_config='gone.sumocfg'\n")],
            "scenario.sumo_config: file not found",
        ),
        "unknown demand edge": (
            [LANE1, "--set", "demand.entries=['nowhere']"],
            "demand.entries: edge 'nowhere'",
        ),
        "unknown vtype": ([LANE1, "--set", "demand.vtypes={ufo=1.0}"], "ufo"),
        "broken SUMO net": ([sumocfg(tmp, garbage_net)], "sumo:"),
        "SUMO error mid-run": ([sumocfg(mid_run, INTERSECTION_NET, unreachable)], "no valid route"),
    }


@pytest.mark.parametrize(
    "name",
    [
        "unknown key",
        "unknown section",
        "wrong type",
        "out-of-range share",
        "shares over 1",
        "missing key",
        "toml syntax",
        "missing file",
        "unknown scenario",
        "malformed --set",
        "--set unknown key",
        "bad --seed",
        "bad --duration",
        "missing sumo config",
        "unknown demand edge",
        "unknown vtype",
        "broken SUMO net",
        "SUMO error mid-run",
    ],
)
def test_bad_input_gives_one_line_and_exit_2(name, tmp_path, cli):
    args, expected = cases(tmp_path)[name]
    out = tmp_path / "run"
    status, stdout, stderr = cli("run", *args, "--out", out, "--quiet")
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert status == 2, (stdout, stderr)
    assert len(lines) == 1, stderr
    assert expected in lines[0], lines[0]
    assert "Traceback" not in stderr + stdout
    assert not out.exists()
    assert not list(tmp_path.glob(".run.incomplete-*")), "temporary run folder left behind"


def test_existing_out_is_not_overwritten_without_flag(tmp_path, cli):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("user data")
    status, _, stderr = cli("run", LANE1, "--out", out, "--duration", "1")
    assert status == 2 and "--out" in stderr and "--overwrite" in stderr
    assert (out / "keep.txt").read_text() == "user data"


def test_failed_run_keeps_the_previous_folder_with_overwrite(tmp_path, cli):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    status, _, _ = cli("run", LANE1, "--out", out, "--overwrite", "--set", "demand.vtypes={ufo=1.0}")
    assert status == 2 and (out / "summary.json").read_text() == "{}"


def test_console_command_reports_bad_input_without_traceback(tmp_path):
    desim = shutil.which("desim") or str(Path(__file__).resolve().parents[2] / ".venv/bin/desim")
    proc = subprocess.run(
        [desim, "run", str(LANE1), "--set", "roles.av_share=2"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "roles.av_share" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_validate_accepts_good_and_rejects_bad(cli):
    status, out, _ = cli("validate", "lane_change/setting2")
    assert status == 0 and "ok: lane_change/setting2" in out
    status, _, err = cli("validate", "lane_change/setting2", "--set", "roles.assignment=lottery")
    assert status == 2 and "roles.assignment" in err and "'quota' or 'bernoulli'" in err


def test_a_gzip_network_runs_and_a_broken_one_is_named(tmp_path, cli):
    # SUMO reads .net.xml.gz, so desim does too (eclipse-sumo's own scenarios ship so): lane-change setting 1
    # with its network gzipped runs the whole pipeline (radio, geo-reference check) as with the plain one
    shutil.copytree(ROOT / "scenarios/lane_change", tmp_path / "lane_change")
    shutil.copy(ROOT / "scenarios/vtypes.add.xml", tmp_path / "vtypes.add.xml")
    folder = tmp_path / "lane_change"
    net = folder / "lane_change.net.xml"
    (folder / "lane_change.net.xml.gz").write_bytes(gzip.compress(net.read_bytes()))
    net.unlink()
    cfg = folder / "lane_change.sumocfg"
    cfg.write_text(cfg.read_text().replace("lane_change.net.xml", "lane_change.net.xml.gz"))
    status, _, err = cli("run", folder / "setting1.toml", "--duration", "20", "--out", tmp_path / "run")
    assert status == 0, err
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["bsm_tx"] > 0
    (tmp_path / "bad").mkdir()
    broken = tmp_path / "bad" / "broken.net.xml.gz"
    broken.write_bytes(gzip.compress(b"<net><edge id='x'><lane></net>"))
    status, _, err = cli("run", sumocfg(tmp_path / "bad", broken), "--out", tmp_path / "run2")
    assert (
        status == 2 and "broken.net.xml.gz: not well-formed XML" in err and len(err.strip().splitlines()) == 1
    )
