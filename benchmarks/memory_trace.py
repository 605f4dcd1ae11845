"""RSS of one dense run along its simulated time (issue 13: memory bounded however long the run).

The dense straight road (scenarios/benchmarks/dense_road, about 200 vehicles, full pipeline, defaults)
runs in this process; every `--every-s` simulated seconds an event of the run's own kernel (a run
component) prints the process's resident set, the Arrow memory pool and glibc's heap (in use and free:
fragmentation), after a garbage collection. A line that levels off is what lets a one-hour run be judged
from a shorter one; benchmarks/memory_run.py measures the peak of whole `desim run` processes instead.

    .venv/bin/python benchmarks/memory_trace.py [--duration-s 900] [--every-s 50]
"""

import argparse
import ctypes
import gc
import json
import tempfile
from pathlib import Path

import pyarrow as pa

from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.kernel.env import Priority

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "benchmarks" / "dense_road" / "dense_road.toml"
MALLINFO2 = [
    "arena",
    "ordblks",
    "smblks",
    "hblks",
    "hblkhd",
    "usmblks",
    "fsmblks",
    "uordblks",
    "fordblks",
    "keepcost",
]


class MallInfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in MALLINFO2]


def _heap_mb() -> tuple[float, float] | None:
    """glibc's main heap (in use, free) in MB, None off glibc."""
    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.mallinfo2.restype = MallInfo2
    except (OSError, AttributeError):
        return None
    info = libc.mallinfo2()
    return round(info.uordblks / 2**20, 1), round(info.fordblks / 2**20, 1)


def _rss_mb() -> float:
    return round(int(Path("/proc/self/statm").read_text().split()[1]) * 4096 / 2**20, 1)


class Probes:
    """A run component (run_one's `components`): at every `every_s` of simulated time, one line of memory
    figures, after a garbage collection."""

    def __init__(self, parts, every_s: float, until_s: float):
        t_s = every_s
        while t_s < until_s:
            parts.kernel.at(t_s, Priority.NORMAL).callbacks.append(lambda _e, t_s=t_s: self.report(t_s))
            t_s += every_s

    @staticmethod
    def report(t_s: float) -> None:
        gc.collect()
        row = {"t_s": t_s, "rss_mb": _rss_mb(), "arrow_mb": round(pa.total_allocated_bytes() / 2**20, 1)}
        heap = _heap_mb()
        if heap is not None:
            row |= {"heap_in_use_mb": heap[0], "heap_free_mb": heap[1]}
        print(json.dumps(row), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=900.0)
    parser.add_argument("--every-s", type=float, default=50.0)
    args = parser.parse_args()
    config, _ = load_scenario(SCENARIO, [f"simulation.duration_s={args.duration_s}"])
    probes = lambda parts: Probes(parts, args.every_s, args.duration_s)  # noqa: E731
    with tempfile.TemporaryDirectory() as tmp:
        run_one(config, Path(tmp) / "run", components=(probes,))


if __name__ == "__main__":
    main()
