"""Radio only on the ns-3-like road: 200 vehicles all sending BSMs at 10 Hz for 20 s (issue 13).

The SUMO twin of the ns-3.37 802.11p reference road (benchmarks/validation/ns3_pdr.py: 3219 m, 3 lanes,
constant speeds, LogDistance n = 2 + Nakagami, ns-3's PHY/MAC attributes, every vehicle connected and a
candidate of every frame), at the default record level ("sample"; `--receptions all` writes every
reception). ns-3.37 takes 67 s for this case on this machine class (issue 13); the target is >= 20x
faster: <= 3.3 s. Wall and CPU time of the run are reported with bare libsumo stepping of the same
configuration, measured in the same process, and, given `--ns3` (a build of
benchmarks/validation/ns3_road.cc, its header has the build line), ns-3.37's own run of the same case
timed in the same process (its CPU time as a child), so the ratio holds on whatever machine it runs.

    .venv/bin/python benchmarks/ns3_road_speed.py [--vehicles 200] [--seed 1] [--receptions none]
        [--ns3 path/to/ns3_road]
"""

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from desim.config import load_scenario
from desim.experiment.run import run_one

NS3_WALL_S, TARGET_S = 67.0, 3.3
"""Issue 13: ns-3.37's wall time for this case, and desim's target (20x faster)."""


def main() -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    sys.path.insert(0, str(Path(__file__).parent / "validation"))
    from dense_road import bare_stepping_s
    from ns3_pdr import DURATION_S, NS3_SETTINGS, build_twin, loss_settings

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--receptions", choices=["all", "sample", "none"], help="default: the run's default")
    parser.add_argument("--ns3", type=Path, help="an ns3_road build: time ns-3.37 on the same case here too")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cfg = build_twin(tmp, args.seed, args.vehicles, all_at_start=True)  # ns-3's nodes all send from t = 0
        overrides = [
            "sumo.collision_action='none'",
            *(s for s in NS3_SETTINGS if not s.startswith("output.receptions=")),  # the PDR check's "all"
            *loss_settings("logdistance_nakagami"),
            f"simulation.duration_s={DURATION_S}",
        ]
        if args.receptions:
            overrides.append(f"output.receptions='{args.receptions}'")
        config, _ = load_scenario(str(cfg), [*overrides, f"simulation.seed={args.seed}"])
        steps = round(DURATION_S / config.simulation.step_length_s)
        bare_wall_s, bare_cpu_s, _ = bare_stepping_s(config, steps, tmp)
        wall0, cpu0 = time.perf_counter(), time.process_time()
        summary = run_one(config, tmp / "run")
        wall_s, cpu_s = time.perf_counter() - wall0, time.process_time() - cpu0
        ns3 = _time_ns3(args.ns3, args.vehicles, args.seed, DURATION_S, tmp) if args.ns3 else {}
    result = {
        "vehicles": args.vehicles,
        "receptions": config.output.receptions,
        "sim_time_s": summary["sim_time_s"],
        "bare_sumo_cpu_s": round(bare_cpu_s, 3),
        "bare_sumo_wall_s": round(bare_wall_s, 3),
        "run_wall_s": round(wall_s, 3),
        "run_cpu_s": round(cpu_s, 3),
        "real_time_factor_cpu": round(summary["sim_time_s"] / cpu_s, 2),
        "speed_up_vs_ns3_cpu": round(NS3_WALL_S / cpu_s, 1),
        "target_s": TARGET_S,
        "bsm_tx": summary["bsm_tx"],
        "bsm_rx": summary["bsm_rx"],
        "dsrc_links_evaluated": summary["dsrc_links_evaluated"],
        **ns3,
    }
    if ns3:
        result["speed_up_vs_ns3_same_run_cpu"] = round(ns3["ns3_cpu_s"] / cpu_s, 1)
    print(json.dumps(result, indent=2))


def _time_ns3(binary: Path, vehicles: int, seed: int, duration_s: float, tmp: Path) -> dict[str, float]:
    """ns-3.37's run of the same case (LogDistance n = 2 + Nakagami): its wall and CPU time (a child)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall0 = time.perf_counter()
    subprocess.run(
        [str(binary), f"--vehicles={vehicles}", "--loss=logdistance_nakagami", f"--seed={seed}",
         f"--duration={duration_s:g}", f"--out={tmp / 'ns3.json'}"],
        check=True, capture_output=True,
    )  # fmt: skip
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"ns3_wall_s": round(time.perf_counter() - wall0, 3), "ns3_cpu_s": round(cpu_s, 3)}


if __name__ == "__main__":
    main()
