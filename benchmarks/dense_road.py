"""Dense straight road at 200, 1,000 and 2,000 vehicles: real-time factor and cost per vehicle-step.

The road of scenarios/benchmarks/dense_road (3 lanes at 20 m/s, 0.1 veh/m, 30 % AVs + 30 % connected,
defaults otherwise) is stretched to hold N vehicles: N / 0.1 m long (2 km for 200), N vehicles on it at
t = 0 (30 m apart per lane) and the same 2 veh/s inflow, which keeps the density (0.1 veh/m x 20 m/s).
The network is built with SUMO's netconvert in a temporary folder. Each size runs the full pipeline
for `--duration-s` simulated seconds at the default record level ("sample"), next to bare
libsumo stepping of the same configuration for the same steps, measured in the same process. CPU time
is this process's (SUMO runs in it through libsumo): on a shared machine it is the one-core figure.
Issue 13 targets: 200 vehicles >= 10x real time, 1,000 >= 2x, 2,000 >= 1x with a cost per vehicle-step
within 1.5x of the 200-vehicle one.

    .venv/bin/python benchmarks/dense_road.py [--vehicles 200 --vehicles 1000] [--duration-s 20]
    .venv/bin/python benchmarks/dense_road.py --radio-only   # BSMs and oracle superframes only
"""

import argparse
import json
import subprocess
import tempfile
import time
from pathlib import Path

import libsumo
import sumo
from libsumo import constants as tc

from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.kernel.rng import RngStreams
from desim.sumo.bridge import SIM_VARS, VEHICLE_VARS, SumoBridge

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "benchmarks" / "dense_road"
DENSITY_PER_M = 0.1
LANES, GAP_PER_LANE_M = 3, 30.0
TARGETS = {200: 10.0, 1000: 2.0, 2000: 1.0}


def write_road(folder: Path, vehicles: int) -> Path:
    """Network, routes and SUMO configuration of the road holding `vehicles`; returns the .sumocfg."""
    length_m = vehicles / DENSITY_PER_M
    (folder / "road.nod.xml").write_text(
        f'<nodes><node id="in" x="0.0" y="0.0"/><node id="out" x="{length_m}" y="0.0"/></nodes>\n'
    )
    (folder / "road.edg.xml").write_text(
        '<edges><edge id="road" from="in" to="out" numLanes="3" speed="20.0" priority="3"/></edges>\n'
    )
    subprocess.run(
        [
            str(Path(sumo.SUMO_HOME) / "bin" / "netconvert"),
            "-n",
            "road.nod.xml",
            "-e",
            "road.edg.xml",
            "-o",
            "road.net.xml",
            "--no-warnings",
        ],
        cwd=folder,
        check=True,
        capture_output=True,
    )
    spacing_m = GAP_PER_LANE_M / LANES
    rows = [
        f'<vehicle id="init{i:04d}" type="passenger" route="r" depart="0.00" departLane="{i % LANES}" '
        f'departPos="{length_m - 10.0 - i * spacing_m:.1f}" departSpeed="max"/>'
        for i in range(vehicles)
    ]
    flow = (
        '<flow id="in" type="passenger" route="r" begin="0.00" end="100000.00" period="0.5" '
        'departLane="random" departSpeed="max"/>'
    )
    routes = "\n".join(['<routes><route id="r" edges="road"/>', *rows, flow, "</routes>"])
    (folder / "road.rou.xml").write_text(routes + "\n")
    vtypes = (SCENARIO.parents[1] / "vtypes.add.xml").resolve()
    cfg = folder / "road.sumocfg"
    cfg.write_text(
        '<configuration><input><net-file value="road.net.xml"/><route-files value="road.rou.xml"/>'
        f'<additional-files value="{vtypes}"/></input><time><step-length value="0.1"/></time>'
        "</configuration>\n"
    )
    return cfg


def bare_stepping_s(config, steps: int, folder: Path) -> tuple[float, float, int]:
    """Wall and CPU seconds of `steps` libsumo steps with the kernel's subscriptions (same SUMO seed), and
    the vehicle-steps (vehicles in the network summed over the steps)."""
    seed = RngStreams(config.simulation.seed).integer("sumo")
    bridge = SumoBridge(
        config.scenario.sumo_config, config.simulation.step_length_s, seed=seed, log_path=folder / "bare.log"
    )
    libsumo.start(["sumo", *bridge.args, "--end", "-1"])
    libsumo.simulation.subscribe(list(SIM_VARS))
    wall0, cpu0 = time.perf_counter(), time.process_time()
    vehicle_steps = 0
    for _ in range(steps):
        libsumo.simulationStep()
        for vid in libsumo.simulation.getSubscriptionResults()[tc.VAR_DEPARTED_VEHICLES_IDS]:
            libsumo.vehicle.subscribe(vid, list(VEHICLE_VARS))
        vehicle_steps += len(libsumo.vehicle.getAllSubscriptionResults())
    wall_s, cpu_s = time.perf_counter() - wall0, time.process_time() - cpu0
    libsumo.close()
    return wall_s, cpu_s, vehicle_steps


def measure(vehicles: int, duration_s: float, radio_only: bool) -> dict[str, object]:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        overrides = [
            f"scenario.sumo_config='{write_road(tmp, vehicles)}'",
            f"simulation.duration_s={duration_s}",
        ]
        if radio_only:
            overrides.append("perception.enabled=false")
        config, _ = load_scenario(SCENARIO / "dense_road.toml", overrides)
        steps = round(duration_s / config.simulation.step_length_s)
        bare_wall_s, bare_cpu_s, _ = bare_stepping_s(config, steps, tmp)
        wall0, cpu0 = time.perf_counter(), time.process_time()
        summary = run_one(config, tmp / "run")
        wall_s, cpu_s = time.perf_counter() - wall0, time.process_time() - cpu0
    sim_s, vehicle_steps = summary["sim_time_s"], vehicles * summary["steps"]
    return {
        "vehicles": vehicles,
        "radio_only": radio_only,
        "sim_time_s": sim_s,
        "steps": summary["steps"],
        "bare_sumo_real_time_factor_cpu": round(sim_s / bare_cpu_s, 1),
        "bare_sumo_wall_s": round(bare_wall_s, 3),
        "run_wall_s": round(wall_s, 3),
        "real_time_factor_wall": round(sim_s / wall_s, 2),
        "run_cpu_s": round(cpu_s, 3),
        "real_time_factor_cpu": round(sim_s / cpu_s, 2),
        "cpu_us_per_vehicle_step": round(cpu_s / vehicle_steps * 1e6, 1),
        "target_real_time_factor": None if radio_only else TARGETS.get(vehicles),
        "bsm_tx": summary["bsm_tx"],
        "dsrc_links_evaluated": summary["dsrc_links_evaluated"],
        "fusion_evaluations": summary["fusion_evaluations"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", type=int, action="append", help="default: 200, 1000 and 2000")
    parser.add_argument("--duration-s", type=float, default=20.0)
    parser.add_argument("--radio-only", action="store_true", help="perception off: BSMs + oracle superframes")
    args = parser.parse_args()
    for vehicles in args.vehicles or list(TARGETS):
        print(json.dumps(measure(vehicles, args.duration_s, args.radio_only), indent=2), flush=True)


if __name__ == "__main__":
    main()
