"""Radio-only run of lane-change setting 3: real-time factor of the kernel + radio layer.

The full run (every vehicle until it leaves) with BSMs at 10 Hz, superframes at 1 Hz (oracle
object lists) and every record written, next to bare libsumo stepping of the same scenario
and routes measured in the same process. Target: >= 20x real time on one core.

    .venv/bin/python benchmarks/radio_run.py [--scenario lane_change/setting3]
"""

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from desim.config import load_scenario
from desim.experiment.run import run_one


def main() -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    from kernel_overhead import bare_stepping_s, run_routes

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="lane_change/setting3")
    args = parser.parse_args()
    config, _ = load_scenario(args.scenario, ["perception.enabled=false"])  # radio only: oracle superframes
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        routes = run_routes(config, tmp)
        bare_s, steps = bare_stepping_s(config, routes, tmp)
        start = time.perf_counter()
        summary = run_one(config, tmp / "run")
        wall_s = time.perf_counter() - start
    result = {
        "scenario": args.scenario,
        "sim_time_s": summary["sim_time_s"],
        "steps": summary["steps"],
        "bare_sumo_s": round(bare_s, 3),
        "bare_sumo_real_time_factor": round(summary["sim_time_s"] / bare_s, 1),
        "radio_run_wall_s": round(wall_s, 3),
        "radio_run_real_time_factor": round(summary["sim_time_s"] / wall_s, 1),
        "bsm_tx": summary["bsm_tx"],
        "superframe_tx": summary["superframe_tx"],
        "dsrc_links_evaluated": summary["dsrc_links_evaluated"],
        "target_real_time_factor": 20,
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
