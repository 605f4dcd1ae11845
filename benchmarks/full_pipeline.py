"""Full pipeline run: real-time factor of LIDAR, tracking, radio, fusion, control and grading together.

Each scenario runs in full (every vehicle until it leaves) with the default configuration and every
table written, next to bare libsumo stepping of the same routes measured in the same process.
Both wall-clock and this process's CPU time are reported: on a shared machine the CPU-time factor
is the one-core figure (SUMO runs in-process through libsumo, so its time is in it too).
Targets: lane-change setting 1 >= 50x, setting 3 >= 10x real time on one core.

    .venv/bin/python benchmarks/full_pipeline.py [--scenario lane_change/setting1 ...] [--repeats 1]
"""

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from desim.config import load_scenario
from desim.experiment.run import run_one

TARGETS = {"lane_change/setting1": 50, "lane_change/setting3": 10}


def measure(scenario: str, repeats: int) -> dict[str, object]:
    sys.path.insert(0, str(Path(__file__).parent))
    from kernel_overhead import bare_stepping_s, run_routes

    config, _ = load_scenario(scenario)
    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        bare_s, _ = bare_stepping_s(config, run_routes(config, tmp), tmp)
        for k in range(repeats):
            wall0, cpu0 = time.perf_counter(), time.process_time()
            summary = run_one(config, tmp / f"run{k}")
            walls.append(time.perf_counter() - wall0)
            cpus.append(time.process_time() - cpu0)
    wall_s, cpu_s, sim_s = statistics.median(walls), statistics.median(cpus), summary["sim_time_s"]
    return {
        "scenario": scenario,
        "sim_time_s": sim_s,
        "steps": summary["steps"],
        "bare_sumo_real_time_factor": round(sim_s / bare_s, 1),
        "run_wall_s": round(wall_s, 3),
        "real_time_factor_wall": round(sim_s / wall_s, 1),
        "run_cpu_s": round(cpu_s, 3),
        "real_time_factor_cpu": round(sim_s / cpu_s, 1),
        "target_real_time_factor": TARGETS.get(scenario),
        "lidar_frames": summary["lidar_frames"],
        "fusion_evaluations": summary["fusion_evaluations"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", action="append", help="default: lane_change/setting1 and setting3")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    for scenario in args.scenario or list(TARGETS):
        print(json.dumps(measure(scenario, args.repeats), indent=2), flush=True)


if __name__ == "__main__":
    main()
