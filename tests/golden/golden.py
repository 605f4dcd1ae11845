"""Golden runs: the outputs of five fixed runs, compared with a saved reference.

A change that must not change what desim computes (a refactoring, a speed-up) keeps every Parquet
table and summary.json (less its wall-clock keys) of these runs identical. The reference is a
manifest of SHA-256 digests, per file of the raw bytes and per table of the content (schema + every
column), committed beside this file; a change of model on purpose regenerates it and says so in
the commit.

Bits depend on the machine's floating-point kernels: numpy dispatches exp, sin, hypot... to AVX-512
code where the CPU has it and OpenBLAS picks its dgemm kernel by CPU (last bits differ, and so, through
a threshold now and then, do detections), so the reference holds one manifest set per platform it was
saved on (keyed by `platform()`), and a case passes if its outputs are those of any of them. `save` after
a change of model replaces them all by this machine's (the others' outputs are no longer known); `save
--add` adds this machine's to them (outputs unchanged, another platform). On a platform with a set of
its own a difference fails; on one without (e.g. a CI machine of another CPU after a `save` here) it
cannot be told from a platform's last bits, so the check is skipped with a message saying so and how
to add the platform (our choice: strict where the reference is known, never silent).

    python tests/golden/golden.py check                  # run the cases, compare (exit 2: platform unknown)
    python tests/golden/golden.py check --keep DIR       # ... keep the run folders in DIR to inspect
    python tests/golden/golden.py save [--add]           # regenerate reference.json (or add a platform)
    python tests/golden/golden.py diff DIR_A DIR_B       # first differing rows of two kept folders
"""

import argparse
import hashlib
import json
import platform as platform_module
import sys
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from desim.config import load_scenario
from desim.experiment.run import run_one

REFERENCE = Path(__file__).with_name("reference.json")
WALL_CLOCK_KEYS = ("wall_time_s", "real_time_factor")
EVERYWHERE = "{x_min_m = -1e9, x_max_m = 1e9}"
HOLE = "{edge = 'hw2', from_m = 100.0, to_m = 600.0}"
RSU = "{x_m = 1600.0, y_m = 150.0, rebroadcast = true, to_cloud = true}"

CASES: dict[str, tuple[str, tuple[str, ...]]] = {
    "lane_change_setting1": ("lane_change/setting1", ()),
    "intersection_setting1": ("intersection/setting1", ()),
    "radio_study": (
        "lane_change/setting1",
        (
            "simulation.duration_s=120",
            "roles.connected_share=0.3",
            f"radio.rsus=[{RSU}]",
            "radio.router.superframe='split'",
            "radio.router.bsm='both'",
            f"radio.cellular.coverage_holes=[{HOLE}]",
            "radio.access_connected='alternating'",
            "radio.congestion_control=true",
            "radio.cellular.loss_probability=0.05",
        ),
    ),
    "simulated_bsms": (
        "lane_change/setting1",
        (
            "simulation.duration_s=150",
            "roles.connected_share=0.3",
            "radio.simulated_bsms=true",
            "perception.bsm_labels=true",
        ),
    ),
    "dense_channel": (
        "benchmarks/dense_road/dense_road",
        ("simulation.duration_s=3", "output.receptions='all'"),
    ),
}
"""name -> (scenario, --set overrides): the full pipeline on both experiments, a radio study with RSUs,
cellular, split routing, coverage holes, alternating access and congestion control, simulated BSMs, and
a congested channel (the dense road, 200 vehicles: overlapping frames, locks, EIFS, EDCA contention; every
reception recorded)."""


def run_case(name: str, folder: Path) -> Path:
    """Run one case into folder/name; returns the run folder."""
    scenario, overrides = CASES[name]
    config, _ = load_scenario(scenario, list(overrides))
    out = folder / name
    run_one(config, out, overwrite=True)
    return out


def defined(column: pa.Array) -> pa.Array:
    """The column with zeros under its nulls: the bytes a Parquet reader leaves under a null of a
    fixed-width column are undefined (they changed with the row groups of the same values)."""
    if column.null_count == 0 or not (pa.types.is_floating(column.type) or pa.types.is_integer(column.type)):
        return column
    values = column.fill_null(0).buffers()[1]
    return pa.Array.from_buffers(column.type, len(column), [column.buffers()[0], values], column.null_count)


def content_digest(table: pa.Table) -> str:
    """SHA-256 of a table's schema and of every column's values (independent of row groups; the bytes
    under nulls are zeroed, see defined())."""
    h = hashlib.sha256(table.schema.to_string().encode())
    for chunked in table.combine_chunks().columns:
        column = defined(chunked.combine_chunks())
        sink = pa.BufferOutputStream()
        with pa.ipc.new_stream(sink, pa.schema([("c", column.type)])) as writer:
            writer.write_table(pa.table({"c": column}))
        h.update(sink.getvalue().to_pybytes())
    return h.hexdigest()


def manifest(run_dir: Path) -> dict[str, str]:
    """file -> digest: every Parquet file's bytes and content, and summary.json less wall-clock keys."""
    out: dict[str, str] = {}
    for path in sorted(run_dir.glob("*.parquet")):
        out[f"{path.name}:bytes"] = hashlib.sha256(path.read_bytes()).hexdigest()
        out[f"{path.name}:content"] = content_digest(pq.read_table(path))
    summary = json.loads((run_dir / "summary.json").read_text())
    for key in WALL_CLOCK_KEYS:
        summary.pop(key, None)
    out["summary.json"] = hashlib.sha256(json.dumps(summary, sort_keys=True).encode()).hexdigest()
    return out


def platform() -> str:
    """This machine's key in the reference: its architecture and numpy's best SIMD dispatch target
    (our choice: what decides the last bits of the run's numpy kernels)."""
    from numpy._core import _multiarray_umath as umath

    targets = [t for t in umath.__cpu_dispatch__ if umath.__cpu_features__.get(t)]
    return f"{platform_module.machine()} numpy {np.__version__} {'+'.join(targets) or 'baseline'}"


def references() -> dict[str, dict[str, dict[str, str]]]:
    """platform -> case -> manifest."""
    return json.loads(REFERENCE.read_text())


def compare_any(name: str, got: dict[str, str], saved: dict[str, dict[str, dict[str, str]]]) -> list[str]:
    """compare() with the case's manifest of the platform it matches best (no lines: one matches)."""
    tries = [compare(cases[name], got) for cases in saved.values() if name in cases]
    return min(tries, key=len) if tries else [f"missing: case {name}"]


def verdict(
    name: str, got: dict[str, str], saved: dict[str, dict[str, dict[str, str]]]
) -> tuple[str, list[str]]:
    """("pass", []) if the case's outputs are a saved platform's; ("fail", lines) if not and this
    platform has a set; ("unknown", [message]) if not and it has none (see the module)."""
    lines = compare_any(name, got, saved)
    if not lines:
        return "pass", []
    here = platform()
    if here in saved:
        return "fail", lines
    known = "; ".join(saved) or "none"
    return "unknown", [
        f"{name}: outputs differ from every saved platform's and this one ({here}) has no reference "
        f"(saved: {known}); check the change, then `python tests/golden/golden.py save --add` here"
    ]


def compare(expected: dict[str, str], got: dict[str, str]) -> list[str]:
    """Lines naming every file whose digest differs, is missing or is new."""
    lines = [f"differs: {k}" for k in sorted(expected.keys() & got.keys()) if expected[k] != got[k]]
    lines += [f"missing: {k}" for k in sorted(expected.keys() - got.keys())]
    lines += [f"new: {k}" for k in sorted(got.keys() - expected.keys())]
    return lines


def run_all(folder: Path) -> dict[str, dict[str, str]]:
    return {name: manifest(run_case(name, folder)) for name in CASES}


def diff_folders(a: Path, b: Path) -> list[str]:
    """For each table of two kept run folders, the first column and row where they differ."""
    lines = []
    for path in sorted(a.glob("*.parquet")):
        other = b / path.name
        if not other.exists():
            lines.append(f"{path.name}: only in {a}")
            continue
        ta, tb = pq.read_table(path), pq.read_table(other)
        if ta.num_rows != tb.num_rows:
            lines.append(f"{path.name}: {ta.num_rows} rows vs {tb.num_rows}")
        for col in ta.column_names:
            if col not in tb.column_names:
                lines.append(f"{path.name}: column {col} only in {a}")
                continue
            xa, xb = ta[col].to_pylist(), tb[col].to_pylist()
            first = next((i for i, (u, v) in enumerate(zip(xa, xb, strict=False)) if u != v), None)
            if first is not None:
                lines.append(f"{path.name}.{col}: row {first}: {xa[first]!r} vs {xb[first]!r}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    for command in ("check", "save"):
        p = sub.add_parser(command)
        p.add_argument("--keep", type=Path, help="keep the run folders here")
        if command == "save":
            p.add_argument("--add", action="store_true", help="add this platform's outputs to the others")
    d = sub.add_parser("diff")
    d.add_argument("a", type=Path)
    d.add_argument("b", type=Path)
    args = parser.parse_args(argv)
    if args.command == "diff":
        lines = diff_folders(args.a, args.b)
        print("\n".join(lines) or "identical tables")
        return 1 if lines else 0
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        got = run_all(folder)
    if args.command == "save":
        saved = references() if args.add else {}
        saved[platform()] = got
        REFERENCE.write_text(json.dumps(saved, indent=1, sort_keys=True) + "\n")
        print(f"wrote {REFERENCE} ({platform()}; {len(saved)} platform(s))")
        return 0
    saved = references()
    verdicts = {name: verdict(name, got[name], saved) for name in CASES}
    lines = [f"{name}: {line}" for name, (v, found) in verdicts.items() if v == "fail" for line in found]
    notes = [line for v, found in verdicts.values() if v == "unknown" for line in found]
    print("\n".join(lines + notes) or "identical to the reference")
    return 1 if lines else 2 if notes else 0


if __name__ == "__main__":
    sys.exit(main())
