"""Names for numba's compiled code in a Linux `perf` profile of a benchmark.

py-spy counts compiled code at the Python line that calls it; perf sees inside it but shows numba's code
as bare addresses. This runs a benchmark script in this process and, when it ends, writes perf's map of
JIT code (/tmp/perf-PID.map) naming each compiled function called from Python (its library: the callees
LLVM compiled into it count with it) and numba's reference counting (NRT_incref / NRT_decref: two atomic
operations per array argument of a compiled call that is not inlined; found this way at ~10 % of the
ns-3-like road, see radio_models.compiled.leaf).

    perf record -F 999 -o perf.data .venv/bin/python benchmarks/perf_map.py benchmarks/ns3_road_speed.py
    perf report -i perf.data --no-children --sort dso,sym
"""

import gc
import os
import runpy
import sys
from pathlib import Path


def compiled_symbols() -> list[tuple[int, str]]:
    """(address, name) of every loaded numba entry point and of NRT's incref/decref, ascending."""
    from numba.core.dispatcher import Dispatcher
    from numba.core.runtime import nrt

    symbols = {}
    for obj in gc.get_objects():
        if isinstance(obj, Dispatcher):
            for cres in obj.overloads.values():
                address = cres.library.get_pointer_to_function(cres.fndesc.mangled_name)
                if address:
                    symbols[address] = f"{obj.py_func.__module__}.{obj.py_func.__qualname__}"
    for name in ("NRT_incref", "NRT_decref"):
        symbols[nrt.rtsys.library.get_pointer_to_function(name)] = f"numba.{name}"
    return sorted(symbols.items())


def write_map(symbols: list[tuple[int, str]], path: Path) -> None:
    """perf's map format: start, size (hex), name; a symbol reaches the next one (at most 1 MiB)."""
    ends = [a for a, _ in symbols[1:]] + [symbols[-1][0] + 4096]
    rows = (f"{a:x} {min(end - a, 1 << 20):x} {name}\n" for (a, name), end in zip(symbols, ends, strict=True))
    path.write_text("".join(rows))


def main() -> None:
    if len(sys.argv) < 2:
        raise SystemExit("usage: perf_map.py BENCHMARK.py [ARGS...] (run it under `perf record`)")
    script = sys.argv[1]
    sys.argv = sys.argv[1:]
    try:
        runpy.run_path(script, run_name="__main__")
    finally:
        path = Path(f"/tmp/perf-{os.getpid()}.map")
        symbols = compiled_symbols()
        write_map(symbols, path)
        print(f"perf_map: {len(symbols)} compiled symbols in {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
