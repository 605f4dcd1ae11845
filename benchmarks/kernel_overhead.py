"""Kernel overhead: desim's kernel (sensing and radio off) against bare libsumo stepping.

Both drive the same scenario, seed and generated routes in this process, with the same
subscriptions (vehicle position, angle, speed, acceleration, lane index and lane id, plus
departures and arrivals). Only the stepping loop is timed, not SUMO's start. Repetitions
alternate so drift on the machine affects both. Target: ratio <= 1.5.

    .venv/bin/python benchmarks/kernel_overhead.py [--scenario lane_change/setting3] [--repeats 3]
"""

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import libsumo
from libsumo import constants as tc

from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.kernel.rng import RngStreams
from desim.sumo.bridge import SIM_VARS, VEHICLE_VARS, SumoBridge
from desim.sumo.demand import write_routes


def run_routes(config, folder: Path) -> Path:
    """The route file a run of `config` generates (same seed, same demand), written into folder."""
    routes = folder / "routes.rou.xml"
    stream = RngStreams(config.simulation.seed).stream("demand")
    write_routes(config.demand, config.scenario.sumo_config, stream, routes)
    return routes


def bare_stepping_s(config, routes: Path, folder: Path) -> tuple[float, int]:
    """Seconds for libsumo.simulationStep + subscription reads until every vehicle has left."""
    streams = RngStreams(config.simulation.seed)  # the same SUMO seed as the kernel run
    bridge = SumoBridge(
        config.scenario.sumo_config,
        config.simulation.step_length_s,
        seed=streams.integer("sumo"),
        log_path=folder / "bare.log",
        route_files=[routes],
    )
    libsumo.start(["sumo", *bridge.args, "--end", "-1"])
    libsumo.simulation.subscribe(list(SIM_VARS))
    steps, start = 0, time.perf_counter()
    while True:
        libsumo.simulationStep()
        steps += 1
        sim = libsumo.simulation.getSubscriptionResults()
        for vid in sim[tc.VAR_DEPARTED_VEHICLES_IDS]:
            libsumo.vehicle.subscribe(vid, list(VEHICLE_VARS))
        libsumo.vehicle.getAllSubscriptionResults()
        if sim[tc.VAR_MIN_EXPECTED_VEHICLES] == 0:
            break
    elapsed = time.perf_counter() - start
    libsumo.close()
    return elapsed, steps


class LoopTimer:
    """Component timing the kernel's stepping loop from the first to the last SUMO step."""

    def __init__(self, ctx):
        self.first = self.last = None
        ctx.stepper.step_hooks.append(self.on_step)

    def on_step(self, _data):
        now = time.perf_counter()
        self.first = self.first or now
        self.last = now


def kernel_stepping_s(config, folder: Path) -> tuple[float, int]:
    timers = []
    summary = run_one(
        config, folder, overwrite=True, components=(lambda ctx: timers.append(LoopTimer(ctx)) or timers[-1],)
    )
    return timers[0].last - timers[0].first, summary["steps"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="lane_change/setting3")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, help="also write the result here")
    args = parser.parse_args()
    config, _ = load_scenario(
        args.scenario, ["radio.enabled=false", "perception.enabled=false", "truth.conflicts='none'"]
    )
    bare, kernel = [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        routes = run_routes(config, tmp)
        for _ in range(args.repeats):
            bare.append(bare_stepping_s(config, routes, tmp))
            kernel.append(kernel_stepping_s(config, tmp / "run"))
    assert bare[0][1] == kernel[0][1], f"step counts differ: bare {bare[0][1]}, kernel {kernel[0][1]}"
    bare_s = statistics.median(b for b, _ in bare)
    kernel_s = statistics.median(k for k, _ in kernel)
    result = {
        "scenario": args.scenario,
        "steps": bare[0][1],
        "bare_sumo_s": round(bare_s, 3),
        "kernel_s": round(kernel_s, 3),
        "ratio": round(kernel_s / bare_s, 3),
        "target_ratio_max": 1.5,
    }
    print(json.dumps(result, indent=2))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
