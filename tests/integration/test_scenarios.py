"""The built-in networks are up to date with their sources; any SUMO configuration runs too."""

import json
import os
import subprocess
import sys

import pyarrow.parquet as pq
from sumo import SUMO_HOME

from tests.conftest import ROOT


def test_regenerating_the_networks_gives_the_committed_files():
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scenarios/build.py"), "--check"], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr


def test_lane_change_network_matches_the_thesis_description():
    import sumolib

    net = sumolib.net.readNet(str(ROOT / "scenarios/lane_change/lane_change.net.xml"))
    main_line = ["hw0", "hw1", "hw1_acc", "hw2", "hw3", "hw3_acc", "hw4"]
    start, end = net.getNode("hw_in").getCoord(), net.getNode("hw_out").getCoord()
    assert abs((end[0] - start[0]) - 3218.69) < 0.01 and start[1] == end[1]  # 2 miles, straight
    length_m = sum(net.getEdge(e).getLength() for e in main_line)
    assert 3218.69 - 60 < length_m <= 3218.69  # the rest is inside the six ramp junctions
    assert {net.getEdge(e).getLaneNumber() for e in ("hw0", "hw2", "hw4")} == {3}
    ramps = [net.getEdge(e) for e in ("on1", "on2", "off1", "off2")]
    ramp_x = sorted(
        e.getToNode().getCoord()[0] if e.getID().startswith("on") else e.getFromNode().getCoord()[0]
        for e in ramps
    )
    assert abs((ramp_x[2] - ramp_x[0]) - 3218.69 / 3) < 300  # interchanges a third of the way apart


def test_intersection_is_an_all_way_stop_with_one_mile_approaches():
    import sumolib

    net = sumolib.net.readNet(str(ROOT / "scenarios/intersection/intersection.net.xml"))
    assert net.getNode("c").getType() == "allway_stop"
    for approach in ("we_in", "sn_in"):
        assert abs(net.getEdge(approach).getLength() - 1609.34) < 15


def bring_your_own(tmp_path):
    """A network desim has never seen: a 3x3 grid with traffic lights, 0.5 s steps, its own flows."""
    env = {**os.environ, "SUMO_HOME": SUMO_HOME}
    subprocess.run(
        [
            os.path.join(SUMO_HOME, "bin", "netgenerate"),
            "--grid",
            "--grid.number",
            "3",
            "--grid.length",
            "150",
            "--tls.guess",
            "true",
            "--default.lanenumber",
            "2",
            "-o",
            str(tmp_path / "grid.net.xml"),
        ],
        check=True,
        capture_output=True,
        env=env,
    )
    (tmp_path / "grid.rou.xml").write_text(
        '<routes><vType id="car" length="4.5" maxSpeed="15"/>'
        '<flow id="f" type="car" begin="0" end="60" number="40" from="A0B0" to="C2C1" departLane="best"/>'
        "</routes>"
    )
    cfg = tmp_path / "grid.sumocfg"
    cfg.write_text(
        '<configuration><input><net-file value="grid.net.xml"/><route-files value="grid.rou.xml"/>'
        '</input><time><step-length value="0.5"/></time></configuration>'
    )
    return cfg


def test_bring_your_own_sumocfg_with_its_step_length_and_role_shares(tmp_path, cli):
    cfg = bring_your_own(tmp_path)
    out = tmp_path / "run"
    status, stdout, stderr = cli(
        "run",
        cfg,
        "--out",
        out,
        "--quiet",
        "--duration",
        "600",
        "--set",
        "roles.av_share=0.4",
        "--set",
        "roles.connected_share=0.3",
    )
    assert status == 0, stderr
    assert "step length: 0.5 s from grid.sumocfg" in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["step_length_s"] == 0.5 and summary["ended_by"] == "all_vehicles_left"
    assert summary["steps"] == round(summary["sim_time_s"] / 0.5)
    assert summary["vehicles_total"] == 40
    assert summary["vehicles_av"] + summary["vehicles_connected"] + summary["vehicles_legacy"] == 40
    assert summary["vehicles_av"] > 0 and summary["vehicles_connected"] > 0 and summary["vehicles_legacy"] > 0
    assert not (out / "routes.rou.xml").exists()  # the configuration's own vehicles
    assert len(pq.read_table(out / "vehicles.parquet")) == 40


def test_scenario_step_length_wins_over_the_sumocfg_and_says_so(tmp_path, cli):
    cfg = bring_your_own(tmp_path)
    toml = tmp_path / "mine.toml"
    toml.write_text(
        f'[scenario]\nname = "mine"\nsumo_config = "{cfg.name}"\n[simulation]\nstep_length_s = 0.2\n'
    )
    status, stdout, _ = cli("run", toml, "--out", tmp_path / "run", "--quiet", "--duration", "10")
    assert status == 0
    assert "step length: 0.2 s from mine.toml (the SUMO configuration says 0.5 s)" in stdout
    assert json.loads((tmp_path / "run/summary.json").read_text())["steps"] == 50


def test_radio_command_writes_curves_and_airtimes(tmp_path, cli):
    status, stdout, stderr = cli(
        "radio",
        "lane_change/setting1",
        "--out",
        tmp_path / "radio",
        "--set",
        "radio.cch.shadowing={type='no_shadowing'}",
        "--set",
        "radio.cch.reception={type='sinr', sensitivity_dbm=-92.0}",
        "--max-distance",
        "800",
    )
    assert status == 0, stderr
    for name in ("radio_cch.csv", "radio_sch.csv", "airtime.csv", "radio.png"):
        assert (tmp_path / "radio" / name).stat().st_size > 0
    assert (tmp_path / "radio/radio.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "closed_form" in stdout and "monte_carlo" in stdout  # a step model without shadowing: closed form
    status, _, stderr = cli("radio", "lane_change/setting1", "--set", "radio.cch.fading={type='nope'}")
    assert status == 2 and "radio.cch.fading" in stderr and "nakagami" in stderr


def test_latency_command_on_the_thesis_budget_and_on_a_run(tmp_path, cli):
    status, stdout, stderr = cli(
        "latency", ROOT / "scenarios/studies/latency_thesis.toml", "--out", tmp_path / "b"
    )
    assert status == 0, stderr
    assert "two_clouds" in stdout and (tmp_path / "b/latency_cdf.png").read_bytes()[:4] == b"\x89PNG"
    status, _, stderr = cli(
        "run", "lane_change/setting1", "--duration", "60", "--out", tmp_path / "run", "--quiet"
    )
    assert status == 0, stderr
    status, stdout, stderr = cli("latency", tmp_path / "run", "--out", tmp_path / "r")
    assert status == 0, stderr
    assert "dsrc_airtime" in stdout and "dsrc_host" in stdout  # hops recorded by the run
    status, _, stderr = cli("latency", tmp_path / "nowhere.toml")
    assert status == 2 and "nowhere.toml" in stderr
