"""A benchmark of this checkout against a baseline checkout, run alternately in the same session.

Runs `command` (a benchmark script and its arguments, printing JSON objects: this checkout's script for
both, so that only desim differs; run in each tree's folder) `--rounds` times with each source tree first
on PYTHONPATH, alternating baseline and this one, and prints per round and as medians the numeric keys
asked for (default run_cpu_s; of several objects with a key, the last), and this one's median over the
baseline's. On a shared VM the same run varies by up to 10 %: alternate rounds and read medians, and
take a difference below that as no measured change (our practice, issue 13 notes). The baseline is
any other checkout, e.g. `git worktree add ../base <commit>` (its numba cache is its own).

    .venv/bin/python benchmarks/ab.py --base ../base --rounds 5 -- benchmarks/dense_road.py \
        --vehicles 200 --duration-s 10
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def measure(tree: Path, command: list[str], keys: list[str]) -> dict[str, float]:
    """The keys' values in the JSON objects `command` prints, run with `tree` first on PYTHONPATH (the
    last object holding a key wins)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    script = str(Path(command[0]).resolve())
    out = subprocess.run(  # in the tree: a `python -m desim...` child finds the tree's desim first too
        [sys.executable, script, *command[1:]], env=env, cwd=tree, check=True, capture_output=True, text=True
    ).stdout
    values, decoder, at = {}, json.JSONDecoder(), 0
    while (start := out.find("{", at)) >= 0:
        obj, at = decoder.raw_decode(out, start)
        values |= {k: float(obj[k]) for k in keys if k in obj}
    missing = [k for k in keys if k not in values]
    if missing:
        raise SystemExit(f"ab: the benchmark printed no {missing} (keys: --key)")
    return values


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, required=True, help="the baseline checkout")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--key", action="append", help="numeric JSON key to compare (default run_cpu_s)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- benchmarks/SCRIPT.py [ARGS]")
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("command: give the benchmark after --, e.g. -- benchmarks/dense_road.py --vehicles 200")
    if not (args.base / "desim").is_dir():
        parser.error(f"--base: {args.base} is not a desim checkout (no desim/ folder in it)")
    keys = args.key or ["run_cpu_s"]
    trees = {"base": args.base.resolve(), "this": HERE}
    runs: dict[str, list[dict[str, float]]] = {"base": [], "this": []}
    for i in range(args.rounds):
        for name, tree in trees.items():
            runs[name].append(measure(tree, command, keys))
        print(f"round {i + 1}: " + "  ".join(f"{n} {runs[n][-1]}" for n in runs), flush=True)
    for key in keys:
        base, this = (statistics.median(r[key] for r in runs[n]) for n in ("base", "this"))
        print(f"{key}: median base {base:g}, this {this:g}, this / base {this / base:.3f}")


if __name__ == "__main__":
    main()
