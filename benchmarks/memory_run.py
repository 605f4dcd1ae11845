"""Peak memory of a dense run against simulated time, per record level (issue 13: bounded memory).

The dense straight road (scenarios/benchmarks/dense_road: about 200 vehicles on 2 km x 3 lanes,
0.1 veh/m, 30 % AVs + 30 % connected, full pipeline) runs as a child `desim run` process for each
simulated duration and each output.receptions level; its peak RSS is that child's ru_maxrss
(os.wait4, so each run is measured alone). A flat RSS from the shortest to the longest duration is
what lets a one-hour run be extrapolated without running it. `--vehicles N` runs the road of
benchmarks/dense_road.py stretched to hold N vehicles instead (issue 13: a 10-minute 2,000-vehicle
run <= 4 GB).

    .venv/bin/python benchmarks/memory_run.py [--duration-s 60 --duration-s 300] [--level all ...]
    .venv/bin/python benchmarks/memory_run.py --vehicles 2000 --duration-s 10 --duration-s 30 --level sample
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "benchmarks" / "dense_road" / "dense_road.toml"
LIMIT_MB = {None: 2048, 2000: 4096}
"""Issue 13: peak RSS of a one-hour dense 200-vehicle run <= 2 GB, a 10-minute 2,000-vehicle one <= 4 GB."""


def measure(duration_s: float, level: str, out: Path, sumo_config: Path | None = None) -> dict[str, object]:
    """One child run (of `sumo_config` on the dense road's settings if given); its peak RSS (MB), wall time
    and output sizes."""
    args = [sys.executable, "-m", "desim.cli", "run", str(SCENARIO), "--out", str(out), "--overwrite"]
    args += ["--set", f"simulation.duration_s={duration_s}", "--set", f"output.receptions='{level}'"]
    if sumo_config is not None:
        args += ["--set", f"scenario.sumo_config='{sumo_config}'"]
    start = time.perf_counter()
    child = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall_s = time.perf_counter() - start
    stderr = child.stderr.read().decode(errors="replace").strip()
    child.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"desim run failed ({level}, {duration_s} s): {stderr.splitlines()[-1:]}")
    summary = json.loads((out / "summary.json").read_text())
    sizes_mb = {p.stem: round(p.stat().st_size / 2**20, 1) for p in out.glob("*.parquet")}
    return {
        "level": level,
        "sim_time_s": summary["sim_time_s"],
        "peak_rss_mb": round(usage.ru_maxrss / 1024, 1),  # Linux: kilobytes
        "wall_s": round(wall_s, 1),
        "real_time_factor": summary["real_time_factor"],
        "vehicles_seen": summary.get("vehicles"),
        "bsm_tx": summary["bsm_tx"],
        "pdr_cch": summary["pdr_cch"],
        "messages_mb": sizes_mb.get("messages"),
        "latency_mb": sizes_mb.get("latency"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, action="append", help="default: 60 and 300")
    parser.add_argument(
        "--level", action="append", choices=["all", "sample", "none"], help="default: all three"
    )
    parser.add_argument("--vehicles", type=int, help="the stretched road of dense_road.py with this many")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        road = None
        if args.vehicles:
            sys.path.insert(0, str(Path(__file__).parent))
            from dense_road import write_road

            road = write_road(Path(tmp), args.vehicles)
        for level in args.level or ["all", "sample", "none"]:
            for duration_s in args.duration_s or [60.0, 300.0]:
                result = measure(duration_s, level, Path(tmp) / f"{level}_{duration_s:g}", road)
                limit = LIMIT_MB.get(args.vehicles, LIMIT_MB[None])
                print(json.dumps({**result, "vehicles": args.vehicles or 200, "limit_mb": limit}), flush=True)


if __name__ == "__main__":
    main()
