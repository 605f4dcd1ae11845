"""DSRC medium throughput: 200 vehicles sending 170-byte BSM frames at 10 Hz on one channel.

The vehicles drive on a 3-lane, 2 km stretch (every one a candidate receiver of every
other: the candidate range of the default models is larger), each with its own phase, served
by the kernel's phased BSM schedule as in a run. Frames go through the EDCA MAC and the medium,
so each transmission costs one MAC access event, one start and one end evaluation over all
candidates. Reported: candidate links
evaluated per wall-clock second (target >= 2 million) and per second of this process's CPU
time (less sensitive to other load on the machine, whose 1-minute load average is reported too), next
to bare SUMO stepping of lane-change setting 3 measured in the same run (steps per second), for scale.

    .venv/bin/python benchmarks/medium_throughput.py [--vehicles 200] [--seconds 5]
"""

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from desim.config import RadioSection, load_scenario
from desim.kernel import Kernel, Priority
from desim.net.devices import CONTINUOUS, DeviceTable
from desim.net.frames import Frame, Message
from desim.net.mac import ChannelMac
from desim.net.medium import Channel, Medium
from desim.schedules import PeriodicSchedule
from desim.world import VehicleStates, World


def build(n: int, seed: int = 1):
    kernel = Kernel(seed)
    world = World()
    ids = [f"v{i}" for i in range(n)]
    rng = np.random.default_rng(seed)
    world.add_static_column("phase.bsm", np.float64, 0.0)
    for vid, phase_s in zip(ids, rng.integers(0, 100, n) * 1e-3, strict=True):
        world.depart(vid, length_m=4.5, width_m=1.8, **{"phase.bsm": phase_s})
    xy = np.column_stack((rng.uniform(0, 2000, n), rng.choice([0.0, 3.2, 6.4], n)))
    world.update(
        VehicleStates(
            0.0,
            ids,
            xy,
            np.full(n, 90.0),
            np.full(n, 30.0),
            np.zeros(n),
            np.zeros(n, np.int16),
            ["e_0"] * n,
            xy[:, 0],
        )
    )
    devices = DeviceTable(world)
    for vid in ids:
        devices.add(vid, 0.0, True, CONTINUOUS)
    radio = RadioSection()
    channels = {
        "cch": Channel("cch", radio.cch, kernel.rng.stream("cch")),
        "sch": Channel("sch", radio.sch, kernel.rng.stream("sch")),
    }
    medium = Medium(kernel, devices, channels, Discard())
    mac = ChannelMac(kernel, medium, "cch", kernel.rng.stream("mac"), queue_limit=16, tap=Discard())
    bsm = PeriodicSchedule(
        kernel, world, "bsm", 0.1, Priority.SEND, lambda w: np.ones(w.n, bool), phased=True
    )
    return kernel, medium, mac, bsm, ids


class Discard:
    """Takes the medium's ended frames and the MAC's drops (the benchmark measures the air, not records)."""

    def put(self, _record) -> None:
        pass


def run(n: int, seconds: float) -> dict:
    kernel, medium, mac, bsm, ids = build(n)
    msg_ids = iter(range(10**9))

    def send(now_s, rows):
        for i in rows:
            message = Message(next(msg_ids), "bsm", ids[i], now_s, b"\0" * 40)
            mac.enqueue(Frame(message, int(i), "cch", "AC_VO", 170, now_s))

    bsm.subscribe(send)
    start, cpu = time.perf_counter(), time.process_time()
    kernel.run(until=seconds)
    wall_s, cpu_s = time.perf_counter() - start, time.process_time() - cpu
    return {
        "vehicles": n,
        "sim_s": seconds,
        "wall_s": round(wall_s, 3),
        "cpu_s": round(cpu_s, 3),
        "links": medium.links_evaluated,
        "links_per_s": round(medium.links_evaluated / wall_s),
        "links_per_cpu_s": round(medium.links_evaluated / cpu_s),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }


def bare_sumo_steps_per_s() -> float:
    sys.path.insert(0, str(Path(__file__).parent))
    from kernel_overhead import bare_stepping_s, run_routes

    config, _ = load_scenario("lane_change/setting3")
    with tempfile.TemporaryDirectory() as tmp:
        wall_s, steps = bare_stepping_s(config, run_routes(config, Path(tmp)), Path(tmp))
    return steps / wall_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", type=int, default=200)
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    result = run(args.vehicles, args.seconds)
    result["target_links_per_s"] = 2_000_000
    result["bare_sumo_steps_per_s_setting3"] = round(bare_sumo_steps_per_s())
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
