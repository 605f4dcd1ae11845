"""Peak memory of a dense run against simulated time, per record level (issue 13: bounded memory).

The dense straight road (scenarios/benchmarks/dense_road: about 200 vehicles on 2 km x 3 lanes,
0.1 veh/m, 30 % AVs + 30 % connected, full pipeline) runs as a child `desim run` process for each
simulated duration and each output.receptions level; its peak RSS is that child's ru_maxrss
(os.wait4, so each run is measured alone). A flat RSS from the shortest to the longest duration is
what lets a one-hour run be extrapolated without running it.

    .venv/bin/python benchmarks/memory_run.py [--duration-s 60 --duration-s 300] [--level all ...]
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
LIMIT_MB = 2048
"""Issue 13: peak RSS of a one-hour dense 200-vehicle run <= 2 GB."""


def measure(duration_s: float, level: str, out: Path) -> dict[str, object]:
    """One child run; its peak RSS (MB), wall time and output sizes."""
    args = [sys.executable, "-m", "desim.cli", "run", str(SCENARIO), "--out", str(out), "--overwrite"]
    args += ["--set", f"simulation.duration_s={duration_s}", "--set", f"output.receptions='{level}'"]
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
        "limit_mb": LIMIT_MB,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, action="append", help="default: 60 and 300")
    parser.add_argument(
        "--level", action="append", choices=["all", "sample", "none"], help="default: all three"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for level in args.level or ["all", "sample", "none"]:
            for duration_s in args.duration_s or [60.0, 300.0]:
                result = measure(duration_s, level, Path(tmp) / f"{level}_{duration_s:g}")
                print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
