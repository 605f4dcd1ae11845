"""Real SUMO scenarios shipped in the eclipse-sumo package, full pipeline (issue 13: a real city scenario).

`fkk_in`: Ingolstadt's city centre (an OSM network, traffic-light programs, 0.2 s steps, about 50
vehicles at once); `A10KW`: a stretch of the A10 motorway near Berlin (0.5 s steps, about 1,000
vehicles at once by 800 s). Each runs as `desim run` does on a bare .sumocfg (defaults otherwise) with
30 % AVs and 30 % connected vehicles for `--duration-s` simulated seconds from the scenario's begin, next
to bare libsumo stepping of the run's own copy of the same configuration (desim.sumo.sumocfg: GUI-only
options dropped, outputs redirected), measured in the same process. CPU time is this process's (SUMO runs
in it through libsumo): on a shared machine it is the one-core figure.

    .venv/bin/python benchmarks/real_scenarios.py [--scenario fkk_in] [--duration-s 180]
"""

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

from dense_road import bare_stepping_s
from sumo import SUMO_HOME

from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.sumo import sumocfg

GAME = Path(SUMO_HOME) / "tools" / "game"
SCENARIOS = {"fkk_in": 180.0, "A10KW": 120.0}
"""Scenario -> default simulated duration (s): fkk_in's whole configured run; A10KW's first 120 s of 1,800
(about 250 vehicles at once by then, 380 by 200 s)."""
ROLES = ["roles.av_share=0.3", "roles.connected_share=0.3"]


def measure(name: str, duration_s: float) -> dict[str, object]:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        config, _ = load_scenario(GAME / f"{name}.sumocfg", [*ROLES, f"simulation.duration_s={duration_s}"])
        copy = sumocfg.prepare(config.scenario.sumo_config, tmp / "bare")
        scenario = config.scenario.model_copy(update={"sumo_config": copy.path})
        bare = config.model_copy(update={"scenario": scenario})
        steps = round(duration_s / config.simulation.step_length_s)
        bare_wall_s, bare_cpu_s, vehicle_steps = bare_stepping_s(bare, steps, tmp)
        wall0, cpu0 = time.perf_counter(), time.process_time()
        summary = run_one(config, tmp / "run")
        wall_s, cpu_s = time.perf_counter() - wall0, time.process_time() - cpu0
    sim_s = summary["sim_time_s"]
    return {
        "scenario": name,
        "sim_time_s": sim_s,
        "steps": summary["steps"],
        "vehicles_at_once_mean": round(vehicle_steps / max(summary["steps"], 1), 1),
        "vehicles_av": summary["vehicles_av"],
        "vehicles_connected": summary["vehicles_connected"],
        "bare_sumo_cpu_s": round(bare_cpu_s, 3),
        "bare_sumo_wall_s": round(bare_wall_s, 3),
        "run_wall_s": round(wall_s, 3),
        "run_cpu_s": round(cpu_s, 3),
        "real_time_factor_cpu": round(sim_s / cpu_s, 2),
        "cpu_us_per_vehicle_step": round(cpu_s / max(vehicle_steps, 1) * 1e6, 1),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "bsm_tx": summary["bsm_tx"],
        "fusion_evaluations": summary["fusion_evaluations"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", choices=sorted(SCENARIOS), action="append", help="default: all")
    parser.add_argument("--duration-s", type=float, help="default: the scenario's (SCENARIOS)")
    args = parser.parse_args()
    for name in args.scenario or list(SCENARIOS):
        print(json.dumps(measure(name, args.duration_s or SCENARIOS[name]), indent=2), flush=True)


if __name__ == "__main__":
    main()
