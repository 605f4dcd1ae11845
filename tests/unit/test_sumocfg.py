"""The run's copy of a foreign .sumocfg (desim.sumo.sumocfg, outputs, additionals) and the crash guard."""

import faulthandler
import os
import re
import signal
import subprocess
from pathlib import Path
from xml.etree import ElementTree

import pytest

from desim.errors import ConfigError
from desim.experiment.guard import run_guarded
from desim.sumo import extra_args, option_names, sumocfg
from desim.sumo.outputs import OutputPlacer
from desim.sumo.preflight import SUMO_BINARY

CFG = """<sumoConfiguration>
    <input><net-file value="nets/a.net.xml"/><route-files value="r1.rou.xml, r2.rou.xml"/>
        <additional-files value="det.add.xml,plain.add.xml"/></input>
    <time><begin value="1:00:00"/></time>
    <output><tripinfo-output value="out/trips.xml"/><summary-output value="stdout"/></output>
    <report><log value="x.log"/></report>
    <gui_only><gui-settings-file value="view.xml"/><quit-on-end value="true"/></gui_only>
    <delay value="50"/>
</sumoConfiguration>
"""
DETECTORS = """<additional>
    <edgeData id="a" file="dump.xml"/><edgeData id="b" type="emissions" file="dump.xml"/>
    <rerouter id="r" edges="e" file="rerouter.def.xml"/>
    <timedEvent type="SaveTLSStates" source="j" dest="sub/dump.xml"/>
</additional>
"""


@pytest.fixture
def prepared(tmp_path) -> sumocfg.PreparedConfig:
    scenario = tmp_path / "scenario"
    scenario.mkdir()
    (scenario / "c.sumocfg").write_text(CFG)
    (scenario / "det.add.xml").write_text(DETECTORS)
    (scenario / "plain.add.xml").write_text("<additional/>")
    return sumocfg.prepare(scenario / "c.sumocfg", tmp_path / "run")


def options(path: Path) -> dict[str, str]:
    return {n.tag: n.get("value") for n in ElementTree.parse(path).iter() if n.get("value") is not None}


def test_gui_only_options_are_dropped_and_said(prepared):
    assert set(prepared.dropped) == {"gui-settings-file", "quit-on-end", "delay"}
    assert not {"gui-settings-file", "quit-on-end", "delay"} & set(options(prepared.path))
    assert "GUI-only SUMO options ignored" in prepared.notes()[0]


def test_inputs_become_absolute_and_outputs_go_into_the_run(prepared, tmp_path):
    got = options(prepared.path)
    scenario, sumo_dir = tmp_path / "scenario", tmp_path / "run" / "sumo"
    assert got["net-file"] == str(scenario / "nets/a.net.xml")
    assert got["route-files"] == f"{scenario / 'r1.rou.xml'},{scenario / 'r2.rou.xml'}"
    assert got["tripinfo-output"] == str(sumo_dir / "trips.xml")
    assert got["log"] == str(sumo_dir / "x.log")
    assert got["summary-output"] == "stdout", "a device is not a file"
    assert prepared.begin_s == 3600.0


def test_additional_file_with_outputs_is_copied_with_its_inputs_absolute(prepared, tmp_path):
    scenario, sumo_dir = tmp_path / "scenario", tmp_path / "run" / "sumo"
    additional = options(prepared.path)["additional-files"].split(",")
    assert additional[1] == str(scenario / "plain.add.xml"), "no outputs: SUMO reads the original"
    copy = ElementTree.parse(additional[0]).getroot()
    files = [e.get("file") or e.get("dest") for e in copy]
    assert files[0] == files[1] == str(sumo_dir / "dump.xml"), "one file shared stays shared"
    assert files[2] == str(scenario / "rerouter.def.xml"), "an input stays an input"
    assert files[3] == str(sumo_dir / "dump-2.xml"), "another file of the same name gets its own"


def test_included_files_and_route_files_with_outputs_are_copied(tmp_path):
    """An <include>d file with outputs (nested) is copied and its copy included; a route file with a
    device output parameter is copied; files without outputs stay the originals."""
    scenario = tmp_path / "scenario"
    (scenario / "sub").mkdir(parents=True)
    (scenario / "c.sumocfg").write_text(
        '<configuration><input><net-file value="a.net.xml"/><route-files value="r.rou.xml,plain.rou.xml"/>'
        '<additional-files value="top.add.xml"/></input></configuration>'
    )
    (scenario / "top.add.xml").write_text('<additional><include href="sub/mid.add.xml"/></additional>')
    (scenario / "sub" / "mid.add.xml").write_text(
        '<additional><include href="leaf.add.xml"/><include href="none.add.xml"/></additional>'
    )
    (scenario / "sub" / "leaf.add.xml").write_text(
        '<additional><laneData id="l" file="lanes.xml"/></additional>'
    )
    (scenario / "sub" / "none.add.xml").write_text("<additional/>")
    (scenario / "r.rou.xml").write_text(
        '<routes><vType id="t"><param key="device.ssm.file" value="out/ssm-t.xml"/></vType></routes>'
    )
    (scenario / "plain.rou.xml").write_text("<routes/>")
    prepared = sumocfg.prepare(scenario / "c.sumocfg", tmp_path / "run")
    sumo_dir = tmp_path / "run" / "sumo"
    got = options(prepared.path)
    routes = got["route-files"].split(",")
    assert routes[1] == str(scenario / "plain.rou.xml")
    param = ElementTree.parse(routes[0]).getroot().find("vType/param")
    assert param.get("value") == str(sumo_dir / "ssm-t.xml")
    mid = ElementTree.parse(got["additional-files"]).getroot().find("include").get("href")
    hrefs = [e.get("href") for e in ElementTree.parse(mid).getroot()]
    assert hrefs[1] == str(scenario / "sub" / "none.add.xml"), "an include without outputs stays the original"
    leaf = ElementTree.parse(hrefs[0]).getroot().find("laneData")
    assert leaf.get("file") == str(sumo_dir / "lanes.xml")
    assert set(prepared.copies) == {
        scenario / "r.rou.xml",
        scenario / "top.add.xml",
        scenario / "sub" / "mid.add.xml",
        scenario / "sub" / "leaf.add.xml",
    }


def test_extra_args_outputs_are_placed_and_gui_options_dropped(tmp_path, monkeypatch):
    scenario = tmp_path / "scenario"
    scenario.mkdir()
    (scenario / "c.sumocfg").write_text(
        '<configuration><input><net-file value="a.net.xml"/></input></configuration>'
    )
    (tmp_path / "det.add.xml").write_text('<additional><edgeData id="e" file="e.xml"/></additional>')
    monkeypatch.chdir(tmp_path)
    extra = ["--tripinfo-output=trips.xml", "--time-to-teleport", "-1", "-a", "det.add.xml", "--verbose",
             "--delay", "20", "-l", "logs/s.log"]  # fmt: skip
    prepared = sumocfg.prepare(scenario / "c.sumocfg", tmp_path / "run", extra)
    sumo_dir = tmp_path / "run" / "sumo"
    copy = prepared.copies[tmp_path / "det.add.xml"]
    assert prepared.extra_args == (
        f"--tripinfo-output={sumo_dir / 'trips.xml'}", "--time-to-teleport", "-1", "-a", str(copy),
        "--verbose", "-l", str(sumo_dir / "s.log"),
    )  # fmt: skip
    assert ElementTree.parse(copy).getroot().find("edgeData").get("file") == str(sumo_dir / "e.xml")
    assert prepared.dropped == ("delay",) and "GUI-only SUMO options ignored: delay" in prepared.notes()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--end", "100"], "--end is set by desim; set simulation.duration_s instead"),
        (["-b=5"], "-b is set by desim; set the <begin> of scenario.sumo_config instead"),
        (["--seed", "3"], "--seed is set by desim; set simulation.seed instead"),
        (["trips.xml"], "'trips.xml' is not an option"),
    ],
)
def test_extra_args_desim_sets_are_refused_in_one_line(args, message):
    assert extra_args.refused(args).startswith(message)
    assert extra_args.refused(["--verbose", "--time-to-teleport", "-1", "--fcd-output", "f.xml"]) is None


def test_output_placer_keeps_devices_and_sockets():
    placer = OutputPlacer(Path("/run/sumo"))
    assert (
        placer.place("NUL", Path("/s")) == "NUL"
        and placer.place("localhost:8000", Path("/s")) == "localhost:8000"
    )
    assert placer.place("a.xml.gz", Path("/s")) == "/run/sumo/a.xml.gz"
    assert placer.place("b/a.xml.gz", Path("/s")) == "/run/sumo/a-2.xml.gz"


def test_sumo_time_values():
    assert sumocfg.sumo_time_s("90.5", "x") == 90.5
    assert sumocfg.sumo_time_s("1:02:03", "x") == 3723.0
    with pytest.raises(ConfigError, match="x: not a time"):
        sumocfg.sumo_time_s("noon", "x")


def test_option_lists_match_the_installed_sumo(tmp_path):
    """The GUI-only and file option lists are those of the SUMO in use (its template and schema)."""
    subprocess.run([SUMO_BINARY, "--save-template", tmp_path / "t.xml"], capture_output=True, check=True)
    subprocess.run([SUMO_BINARY, "--save-schema", tmp_path / "s.xsd"], capture_output=True, check=True)
    gui = {n.tag for n in ElementTree.parse(tmp_path / "t.xml").getroot().find("gui_only")}
    assert gui == option_names.GUI_ONLY_OPTIONS - {"osg-view"}
    schema = (tmp_path / "s.xsd").read_text()
    file_options = set(re.findall(r'name="([\w.\-]+)" type="fileOptionType"', schema))
    known = option_names.INPUT_FILE_OPTIONS | option_names.OUTPUT_FILE_OPTIONS | option_names.GUI_ONLY_OPTIONS
    assert file_options - known == set()


def test_guard_reports_a_child_killed_by_a_signal(tmp_path, capfd):
    def crash() -> int:
        faulthandler.disable()  # pytest's traceback dump of the child is not what is tested
        os.kill(os.getpid(), signal.SIGSEGV)
        return 0

    status = run_guarded(crash, lambda pid: tmp_path)
    err = capfd.readouterr().err.strip()
    assert status == 128 + signal.SIGSEGV
    assert err.count("\n") == 0 and "SIGSEGV" in err and "crashed inside SUMO" in err and str(tmp_path) in err


def test_guard_passes_the_exit_status_through():
    assert run_guarded(lambda: 3, lambda pid: Path("/nonexistent")) == 3


def test_route_files_in_extra_args_are_refused_with_generated_demand():
    from desim.config import load_scenario

    scenarios = Path(__file__).resolve().parents[2] / "scenarios"
    extra = ["sumo.extra_args=['-r', 'more.rou.xml']"]
    with pytest.raises(ConfigError, match="--route-files is set by desim when \\[demand\\] generates routes"):
        load_scenario(scenarios / "studies" / "eebl.toml", extra)
    load_scenario(scenarios / "benchmarks" / "dense_road" / "dense_road.toml", extra)  # no [demand]: passed


def test_output_prefix_folder_is_made_in_the_run_and_may_not_leave_it(tmp_path):
    """SUMO prepends output-prefix to each output's last path component and fails on a missing folder."""
    scenario = tmp_path / "scenario"
    scenario.mkdir()
    (scenario / "c.sumocfg").write_text(
        '<configuration><input><net-file value="a.net.xml"/></input>'
        '<output><output-prefix value="res/run1_"/><tripinfo-output value="t.xml"/></output></configuration>'
    )
    prepared = sumocfg.prepare(scenario / "c.sumocfg", tmp_path / "run")
    assert (tmp_path / "run" / "sumo" / "res").is_dir() and prepared.output_prefix == "res/run1_"
    sumocfg.prepare(scenario / "c.sumocfg", tmp_path / "run2", ["--output-prefix", "/abs/p_"])
    assert (tmp_path / "run2" / "sumo" / "abs").is_dir(), "extra_args win; an absolute prefix nests too"
    with pytest.raises(ConfigError, match=r"output-prefix: '\.\./x_' leaves the run folder"):
        sumocfg.prepare(scenario / "c.sumocfg", tmp_path / "run3", ["--output-prefix=../x_"])
