"""Sweep throughput: the same small sweep serially and on a 2-worker Dask LocalCluster.

8 short runs of lane-change setting 1 (2 tx powers x 4 repetitions), serially in this process
and on a LocalCluster of single-threaded worker processes, each into a fresh folder. Rounds
alternate serial and Dask so that load from other processes on a shared machine hits both;
the ratio of the summed times is the result, per-round ratios show the noise. The cluster is
started once and its workers import desim before the clock starts (the serial side runs in a
process that has desim imported too); the start-up time is printed as well. Every table must
match the first serial one (without wall-clock keys). Target: >= 1.8x on 2 cores.

    .venv/bin/python benchmarks/sweep_throughput.py [--rounds 3] [--runs-per-point 4] [--workers 2]
"""

import argparse
import json
import logging
import os
import tempfile
import time
from pathlib import Path

from desim.experiment.executors import NOT_IN_TABLE, run_sweep
from desim.experiment.sweep import make_sweep

RUN = ["simulation.duration_s=60", "demand.vehicles=20", "demand.depart_window_s=30"]  # ~2-3 s per run


def warm_up() -> int:
    """Import what a run needs (on a Dask worker, before timing)."""
    import desim.experiment.run  # noqa: F401

    return os.getpid()


def load_average() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0]) if Path("/proc/loadavg").exists() else -1.0


def main() -> None:
    from distributed import Client, LocalCluster

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--runs-per-point", type=int, default=4)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    sweep_data = {
        "sweep": {"scenario": "lane_change/setting1", "repetitions": args.runs_per_point, "set": RUN},
        "grid": {"radio.cch.tx_power_dbm": [10, 23]},
    }
    start = time.perf_counter()
    cluster = LocalCluster(
        n_workers=args.workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    client = Client(cluster)
    client.run(warm_up)
    startup_s = time.perf_counter() - start
    serial_s, dask_s, tables, load = [], [], [], [load_average()]
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for executor, times in (("serial", serial_s), ("dask", dask_s)):
                sweep = make_sweep(sweep_data, name=f"{executor}{k}")
                scheduler = cluster.scheduler_address if executor == "dask" else None
                start = time.perf_counter()
                table = run_sweep(
                    sweep, Path(tmp) / sweep.name, executor=executor, scheduler=scheduler, progress=False
                )
                times.append(time.perf_counter() - start)
                tables.append(table.drop(columns=list(NOT_IN_TABLE)))
            load.append(load_average())
    client.close()
    cluster.close()
    result = {
        "runs_per_sweep": len(tables[0]),
        "workers": args.workers,
        "cpu_count": os.cpu_count(),
        "serial_s": [round(t, 2) for t in serial_s],
        "dask_s": [round(t, 2) for t in dask_s],
        "ratio_per_round": [round(s / d, 2) for s, d in zip(serial_s, dask_s, strict=True)],
        "speedup": round(sum(serial_s) / sum(dask_s), 2),
        "dask_cluster_startup_s": round(startup_s, 2),
        "speedup_with_one_startup_per_sweep": round(
            sum(serial_s) / (sum(dask_s) + len(dask_s) * startup_s), 2
        ),
        "load_average_1min": load,
        "tables_identical": all(t.equals(tables[0]) for t in tables),
        "target_speedup": 1.8,
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
