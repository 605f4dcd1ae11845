"""Cost of the control loop: the full pipeline with control on and off, same scenario and seed.

Runs alternate (on, off, on, off, ...) so a machine load that drifts hits both alike; reports the
median real-time factor of each, and the time spent inside the control step itself (all AVs per
LIDAR frame), measured by wrapping AutonomousControl.on_frame. On a shared machine the CPU-time
factor (simulated time / process CPU time, set-up and writing included) is the steadier figure.
Targets with control on: lane-change setting 1 at least 50x real time, setting 3 at least 10x.

    .venv/bin/python benchmarks/control_loop.py [--scenario lane_change/setting1] [--repetitions 2]
"""

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from desim.config import load_scenario
from desim.control.loop import AutonomousControl
from desim.experiment.run import run_one

_timer = {"s": 0.0, "calls": 0}


def _timed(frame):
    def wrapper(self, now_s, rows):
        start = time.perf_counter()
        frame(self, now_s, rows)
        _timer["s"] += time.perf_counter() - start
        _timer["calls"] += 1

    return wrapper


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="lane_change/setting1")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repetitions", type=int, default=2)
    args = parser.parse_args()
    AutonomousControl.on_frame = _timed(AutonomousControl.on_frame)
    rtf, cpu_rtf = {"on": [], "off": []}, {"on": [], "off": []}
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repetitions):
            for mode in ("on", "off"):
                overrides = [
                    f"simulation.seed={args.seed}",
                    f"control.enabled={'true' if mode == 'on' else 'false'}",
                ]
                config, _ = load_scenario(args.scenario, overrides)
                _timer.update(s=0.0, calls=0)
                cpu_s = time.process_time()
                summary = run_one(config, Path(tmp) / f"{mode}{rep}")
                cpu_s = time.process_time() - cpu_s
                rtf[mode].append(summary["sim_time_s"] / summary["wall_time_s"])
                cpu_rtf[mode].append(summary["sim_time_s"] / cpu_s)
                runs[mode] = (summary, dict(_timer))
    on, timer = runs["on"]
    off, _ = runs["off"]
    result = {
        "scenario": args.scenario,
        "seed": args.seed,
        "sim_time_s": {"on": on["sim_time_s"], "off": off["sim_time_s"]},
        "real_time_factor_median": {m: round(statistics.median(v), 1) for m, v in rtf.items()},
        "real_time_factor_runs": {m: [round(x, 1) for x in v] for m, v in rtf.items()},
        "cpu_time_factor_median": {m: round(statistics.median(v), 1) for m, v in cpu_rtf.items()},
        "control_step_s": round(timer["s"], 3),
        "control_step_calls": timer["calls"],
        "control_step_mean_us": round(1e6 * timer["s"] / max(timer["calls"], 1), 1),
        "control_share_of_wall": round(timer["s"] / on["wall_time_s"], 4),
        "effects": {
            key: {"on": on.get(key), "off": off.get(key)}
            for key in ("collisions", "conflicts", "min_ttc_s", "fn_events", "success_pct", "control_avs")
        },
        "control": {k: v for k, v in on.items() if k.startswith("control_")},
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
