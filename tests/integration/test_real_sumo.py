"""Real SUMO configurations run end to end with 30 % AVs and 30 % connected vehicles.

Two kinds: the scenarios shipped inside the eclipse-sumo package (tools/game: OSM-derived city and
motorway networks, a gzip network, TLS programs, meandata in additional files, persons, taxis, rail,
GUI-only options), and two city-like networks generated here with netgenerate (a grid with traffic
lights, a random network with sidewalks) and randomTrips demand. Each must leave the scenario's folder
untouched and put SUMO's own outputs into RUN/sumo/.
"""

import json
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from sumo import SUMO_HOME

SUMO_BIN = Path(SUMO_HOME) / "bin"
RANDOM_TRIPS = Path(SUMO_HOME) / "tools" / "randomTrips.py"
GAME = Path(SUMO_HOME) / "tools" / "game"
ROLES = ("--set", "roles.av_share=0.3", "--set", "roles.connected_share=0.3")


def folder_state(folder: Path) -> dict[str, float]:
    """File -> modification time of everything under a scenario's folder."""
    return {str(p): p.stat().st_mtime for p in folder.rglob("*") if p.is_file()}


def run_config(cli, sumocfg: Path, out: Path, *extra: str) -> dict:
    """`desim run` a configuration; checks exit 0, the scenario folder untouched, the run's sumo/ folder."""
    before = folder_state(sumocfg.parent)
    status, stdout, stderr = cli("run", sumocfg, "--out", out, "--quiet", *ROLES, *extra)
    assert status == 0, stderr
    assert folder_state(sumocfg.parent) == before, "SUMO wrote into the scenario's folder"
    assert (out / "sumo" / "README.md").is_file() and (out / "sumo" / "input" / sumocfg.name).is_file()
    return json.loads((out / "summary.json").read_text())


def sumo_outputs(out: Path) -> set[str]:
    return {p.name for p in (out / "sumo").iterdir() if p.is_file() and p.stat().st_size > 0}


PACKAGED = {
    # name: (duration_s, outputs that must land in RUN/sumo/)
    "cross": (40, {"netstate.xml", "tlsstate.xml"}),  # TLS program in an additional file, meandata
    "fkk_in": (40, {"netstate.xml", "tlsstate.xml"}),  # Ingolstadt (OSM), .net.xml.gz, TLS program
    "square": (40, {"netstate.xml", "tripinfos.xml"}),  # routes given as additional files
    "bs3d": (40, {"netstate.xml"}),  # Braunschweig; osg-view is refused by `sumo`
    "rail_demo": (40, {"tripinfos.xml"}),  # trains; GUI-only delay and start
    "DRT": (40, {"tripinfos.xml"}),  # persons and taxis (demand responsive transport), <game>
}


@pytest.mark.parametrize("name", sorted(PACKAGED))
def test_packaged_sumo_scenarios_run(name, tmp_path, cli):
    duration_s, outputs = PACKAGED[name]
    out = tmp_path / "run"
    summary = run_config(cli, GAME / f"{name}.sumocfg", out, "--duration", str(duration_s))
    assert summary["sim_time_s"] == pytest.approx(duration_s)
    assert summary["vehicles_total"] >= 1
    assert outputs <= sumo_outputs(out), sorted(sumo_outputs(out))


@pytest.mark.slow
def test_osm_motorway_with_seven_route_files(tmp_path, cli):
    """A10KW: Berlin ring motorway from OSM, seven route files, verbose SUMO (its stdout goes to sumo.log)."""
    out = tmp_path / "run"
    summary = run_config(cli, GAME / "A10KW.sumocfg", out, "--duration", "30")
    assert summary["vehicles_av"] >= 10 and summary["vehicles_connected"] >= 10
    assert {"netstate.xml"} <= sumo_outputs(out)
    assert "Loading net-file" in (out / "sumo.log").read_text()


def sh(*args: object, cwd: Path) -> None:
    subprocess.run([str(a) for a in args], cwd=cwd, check=True, capture_output=True, timeout=120)


def random_trips(net: str, out: str, *extra: object, cwd: Path) -> None:
    sh(sys.executable, RANDOM_TRIPS, "-n", net, "-o", out, "--validate", *extra, cwd=cwd)


GRID_ADDITIONAL = """<additional>
    <edgeData id="edges" period="30" file="meandata/edges.xml"/>
    <laneData id="lanes" file="lanes.xml"/>
    <inductionLoop id="loop" lane="B1B2_0" pos="50" period="30" file="loop.xml"/>
    <timedEvent type="SaveTLSSwitchTimes" source="B1" dest="tls-switches.xml"/>
</additional>
"""
GRID_CFG = """<configuration>
    <input><net-file value="grid.net.xml.gz"/><route-files value="grid.rou.xml"/>
        <additional-files value="detectors.add.xml"/></input>
    <time><begin value="20"/><end value="80"/><step-length value="0.1"/></time>
    <output><tripinfo-output value="out/trips.xml"/><summary-output value="summary.xml"/></output>
    <report><log value="sumo-own.log"/><error-log value="errors.log"/></report>
    <gui_only><gui-settings-file value="no-such-settings.xml"/><start value="true"/></gui_only>
    <delay value="100"/>
</configuration>
"""


def test_output_prefix_with_a_folder_lands_in_the_run(tmp_path, cli):
    """SUMO prepends --output-prefix to each output's file name; a folder in it is made inside RUN/sumo/."""
    out = tmp_path / "run"
    extra = ("--set", "sumo.extra_args=['--output-prefix', 'sub/p_']")
    run_config(cli, GAME / "cross.sumocfg", out, "--duration", "10", *extra)
    assert {"p_netstate.xml", "p_tlsstate.xml"} <= {p.name for p in (out / "sumo" / "sub").iterdir()}


@pytest.fixture
def grid_city(tmp_path) -> Path:
    """A 4 x 4 grid of 150 m blocks with traffic lights everywhere (gzip network), trips from t = 20 s."""
    folder = tmp_path / "grid"
    folder.mkdir()
    sh(SUMO_BIN / "netgenerate", "--grid", "--grid.number", 4, "--grid.length", 150,
       "--default-junction-type", "traffic_light", "-o", "grid.net.xml.gz", cwd=folder)  # fmt: skip
    random_trips("grid.net.xml.gz", "grid.rou.xml", "-b", 20, "-e", 80, "-p", 0.8, "--seed", 1, cwd=folder)
    (folder / "detectors.add.xml").write_text(GRID_ADDITIONAL)
    (folder / "grid.sumocfg").write_text(GRID_CFG)
    return folder / "grid.sumocfg"


def test_generated_grid_with_traffic_lights(grid_city, tmp_path, cli):
    """Begin 20 s, end 80 s (so 60 s of run), GUI-only options, <log>/<error-log>, meandata, a detector."""
    out = tmp_path / "run"
    summary = run_config(cli, grid_city, out)
    assert summary["sim_time_s"] == pytest.approx(60.0) and summary["ended_by"] == "duration"
    assert summary["vehicles_av"] >= 5 and summary["vehicles_connected"] >= 5
    expected = {"edges.xml", "lanes.xml", "loop.xml", "tls-switches.xml", "trips.xml", "summary.xml"}
    assert expected | {"sumo-own.log"} <= sumo_outputs(out)
    vehicles = pq.read_table(out / "vehicles.parquet").to_pydict()
    assert 0.0 <= min(vehicles["depart_s"]) < 60.0, "run times count from SUMO's begin"
    conflicts = pq.read_table(out / "conflicts.parquet").to_pydict()  # on the run's clock
    assert conflicts["begin_s"] and all(
        0.0 <= t <= 60.0 for t in conflicts["begin_s"] + conflicts["min_ttc_time_s"]
    )
    assert '<interval begin="20.00" end="50.00"' in (out / "sumo" / "edges.xml").read_text()
    readme = (out / "sumo" / "README.md").read_text()
    assert "gui-settings-file" in readme and "delay" in readme and "SUMO time 20 s" in readme


RANDOM_CFG = """<configuration>
    <input><net-file value="rand.net.xml"/>
        <route-files value="cars.rou.xml,peds.rou.xml,bus.rou.xml"/>
        <additional-files value="wrap.add.xml"/></input>
    <time><end value="60"/></time>
    <output><tripinfo-output value="tripinfo.xml"/><personinfo-output value="persons.xml"/></output>
</configuration>
"""


@pytest.fixture
def random_city(tmp_path) -> Path:
    """A random network with sidewalks; cars, pedestrians and buses in three route files."""
    folder = tmp_path / "rand"
    folder.mkdir()
    sh(SUMO_BIN / "netgenerate", "--rand", "--rand.iterations", 80, "--seed", 2, "--sidewalks.guess",
       "--tls.guess", "-o", "rand.net.xml", cwd=folder)  # fmt: skip
    random_trips(
        "rand.net.xml", "cars.rou.xml", "-e", 60, "-p", 0.8, "--prefix", "car", "--seed", 1, cwd=folder
    )
    sh(sys.executable, RANDOM_TRIPS, "-n", "rand.net.xml", "-o", "peds.rou.xml", "-e", 60, "-p", 3,
       "--pedestrians", "--prefix", "ped", "--seed", 3, cwd=folder)  # fmt: skip
    random_trips("rand.net.xml", "bus.rou.xml", "-e", 60, "-p", 10, "--vehicle-class", "bus",
                 "--prefix", "bus", "--seed", 4, cwd=folder)  # fmt: skip
    (folder / "rand.sumocfg").write_text(RANDOM_CFG)
    (folder / "wrap.add.xml").write_text('<additional><include href="more/edges.add.xml"/></additional>')
    (folder / "more").mkdir()
    (folder / "more" / "edges.add.xml").write_text(
        '<additional><edgeData id="e" period="30" file="rand-edges.xml"/></additional>'
    )
    return folder / "rand.sumocfg"


def test_generated_random_city_with_persons_and_buses(random_city, tmp_path, cli, monkeypatch):
    """Persons are not vehicles (no role, no V2X); buses get roles like any vehicle. Meandata in an
    included additional file and an output named in sumo.extra_args (relative to the working folder)
    land in RUN/sumo/ too."""
    out, cwd = tmp_path / "run", tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    extra = ("--set", "sumo.extra_args=['--vehroute-output', 'routes-out.xml', '--time-to-teleport', '-1']")
    summary = run_config(cli, random_city, out, *extra)
    assert not list(cwd.iterdir()), "an output of sumo.extra_args landed in the working folder"
    assert summary["sim_time_s"] == pytest.approx(60.0)
    assert summary["vehicles_av"] >= 5 and summary["vehicles_connected"] >= 5
    ids = pq.read_table(out / "vehicles.parquet").column("vehicle_id").to_pylist()
    assert not [i for i in ids if i.startswith("ped")], "a person became a V2X vehicle"
    assert [i for i in ids if i.startswith("bus")], "no bus departed"
    assert {"tripinfo.xml", "persons.xml", "rand-edges.xml", "routes-out.xml"} <= sumo_outputs(out)


def test_console_run_failing_mid_run_prints_one_line(tmp_path):
    """Through the `desim` command (the run in a child process): one line, status 2, nothing left."""
    net = Path(__file__).resolve().parents[2] / "scenarios/intersection/intersection.net.xml"
    routes = tmp_path / "bad.rou.xml"
    routes.write_text(
        '<routes><vType id="t"/><trip id="bad" type="t" depart="5" from="we_out" to="we_in"/></routes>'
    )
    cfg = tmp_path / "bad.sumocfg"
    cfg.write_text(
        f'<configuration><input><net-file value="{net}"/><route-files value="{routes}"/></input>'
        "</configuration>"
    )
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "desim.cli",
            "run",
            str(cfg),
            "--out",
            str(out),
            "--quiet",
            "--duration",
            "20",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "no valid route" in lines[0], proc.stderr
    assert not out.exists() and not list(tmp_path.glob(".run.incomplete-*"))
