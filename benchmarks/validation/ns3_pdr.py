"""desim's packet delivery ratio against ns-3.37's IEEE 802.11p stack on the same road.

The reference (../shared/reference/ns3-3.37-80211p/, its README says how ns-3 ran): a straight 3219 m
road, 3 lanes 3.2 m apart, 100 vehicles at uniform positions from t = 0 with constant speeds
U[25, 33] m/s, every vehicle broadcasting a 236 B frame every 100 ms for 20 s at 6 Mb/s, 20 dBm;
packets generated before 1 s are not counted; PDR in 50 m bins of sender-receiver distance.

desim runs a SUMO twin of that road (built here with netconvert, longer by EXTRA_M so that no vehicle
leaves within 20 s, as ns-3's constant-velocity nodes do not) with the `NS3_SETTINGS` below, each
mirroring an ns-3.37 attribute of the reference, and reads PDR from its `messages` table: delivered /
candidate receptions per bin (the candidate range is set beyond the road, so every vehicle is a
candidate). Prints both curves and their largest gap, writes `pdr_vs_ns3.csv`, `.json` and `.png`.

    .venv/bin/python benchmarks/validation/ns3_pdr.py [--out runs/validation_ns3] [--seed 1]

Against any other output of benchmarks/validation/ns3_road.cc (e.g. benchmarks/validation/ns3_cases/),
name the file, its vehicle count and loss chain (the twin then has that many vehicles):

    .venv/bin/python benchmarks/validation/ns3_pdr.py --reference FILE --vehicles 200 \
        --loss logdistance_nakagami --exponent 2.5 [--seed 1]

On the same road as ns-3 (ns3_cases/twin_*: ns3_road.cc run on the twin's own placements, written by
`--write-placements FILE`): `--all-at-start` (every vehicle from the first step, as ns-3's nodes).
"""

import argparse
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import sumo

from analysis.plotting import new_figure, save_figure
from desim.config import load_scenario
from desim.experiment.run import run_one

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT.parent / "shared" / "reference" / "ns3-3.37-80211p"
ROAD_M, EXTRA_M, LANES, LANE_WIDTH_M, VEHICLES = 3219.0, 800.0, 3, 3.2, 100
WARMUP_S, DURATION_S, BIN_M = 1.0, 20.0, 50.0
FRIIS_1M_DB = 47.85
"""Free-space loss at 1 m and 5.89 GHz, 20 log10(4 pi f / c): the reference's LogDistance L0."""
TWO_RAY_CROSSOVER_M = 555.5
"""ns-3 TwoRayGroundPropagationLossModel crossover 4 pi ht hr / lambda at ht = hr = 1.5 m, 5.89 GHz."""

NS3_SETTINGS = [
    "radio.preset='ns3_wave'",  # ns-3.37's PHY, CCA and MAC attributes (desim.config.radio_presets)
    "roles.connected_share=1.0",  # every vehicle broadcasts (the reference's 100 nodes)
    "radio.cch.tx_power_dbm=20",  # TxPowerStart/End 20 dBm
    "radio.cch.candidate_range_m=5000",  # every vehicle a candidate (the reference counts all)
    "schedules.phase_resolution_s=1e-6",  # first packets at U[0, 100 ms), continuous
    "radio.security='certificate'",  # 40 B BSM + 160 B + WSMP + LLC + MAC + FCS = 237 B (ns-3: 236)
    "truth.conflicts='none'",
    "output.positions=false",
    "output.receptions='all'",  # every rx row: the PDR of the BSMs generated after the warm-up
]


def loss_settings(loss: str, exponent: float = 2.0) -> list[str]:
    """desim's path loss and fading mirroring an ns-3 chain of ns3_road.cc: `tworay` (TwoRayGround, Friis
    up to the crossover) or `logdistance_nakagami` (LogDistance `exponent` from 47.85 dB at 1 m, then
    Nakagami m = 1.5 / 0.75 / 0.75 split at 80 and 200 m)."""
    if loss == "tworay":
        return [
            f"radio.cch.pathloss={{type='log_distance', exponent=2.0, reference_loss_db={FRIIS_1M_DB}, "
            f"breakpoint_m={TWO_RAY_CROSSOVER_M}, exponent2=4.0}}",
            "radio.cch.fading={type='no_fading'}",
        ]
    if loss == "logdistance_nakagami":
        return [
            f"radio.cch.pathloss={{type='log_distance', exponent={float(exponent)}, "
            f"reference_loss_db={FRIIS_1M_DB}}}",
            "radio.cch.fading={type='nakagami', m_near=1.5, m_far=0.75, breakpoint_m=80.0, "
            "breakpoint2_m=200.0}",
        ]
    raise ValueError(f"unknown loss {loss!r} (tworay | logdistance_nakagami)")


LOSS_MODELS = {
    "logdistance2_nakagami_n100": loss_settings("logdistance_nakagami", 2.0),
    "tworay_n100": loss_settings("tworay"),
}
"""Reference file -> the loss models that mirror its ns-3 chain (LogDistance n=2 + Nakagami; TwoRayGround)."""


def placements(seed: int, vehicles: int = VEHICLES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The twin's vehicles: x (m, ascending), lane and speed (m/s), drawn as ns-3's are (uniform)."""
    rng = np.random.default_rng(seed)
    x_m = np.sort(rng.uniform(0.0, ROAD_M, vehicles))
    return x_m, rng.integers(0, LANES, vehicles), rng.uniform(25.0, 33.0, vehicles)


def write_placements(path: Path, seed: int, vehicles: int = VEHICLES) -> None:
    """The twin's placements as ns3_road.cc's --placements file ("x lane speed" lines)."""
    x_m, lane, speed = placements(seed, vehicles)
    path.write_text(
        "".join(f"{float(x)!r} {int(k)} {float(v)!r}\n" for x, k, v in zip(x_m, lane, speed, strict=True))
    )


def build_twin(folder: Path, seed: int, vehicles: int = VEHICLES, all_at_start: bool = False) -> Path:
    """The road, its vehicles (seeded positions, lanes and speeds) and a .sumocfg; returns it.

    SUMO holds back a vehicle whose departure position is too close to another's (its insertion checks),
    so by default some enter seconds late (at 100 vehicles 14-52 of 100 at t = 0, 2-5 % fewer BSMs than
    ns-3's nodes send; at 200, 52 of 200 and 26 % fewer). `all_at_start` inserts every vehicle at its
    position at the first step (insertionChecks="none"; run it with sumo.collision_action = "none", as
    ns-3's nodes never collide), as the comparison on the same road does (ns3_cases/README.md). Against
    the shipped reference (other placements) it gives max gaps Nakagami 0.018 / 0.011 / 0.009 and two-ray
    0.053 / 0.016 / 0.035 for seeds 1-3 (default 0.015 / 0.009 / 0.014 and 0.041 / 0.014 / 0.042; the
    check against it keeps the default): ns-3.37's own runs of five placements spread by 0.055-0.073 in
    the two-ray bins from 300 to 450 m (<= 0.015 with Nakagami), so a two-ray gap near 0.05 there is
    placement variance, not a model difference."""
    length_m = ROAD_M + EXTRA_M
    (folder / "road.nod.xml").write_text(
        f'<nodes><node id="a" x="0" y="0"/><node id="b" x="{length_m}" y="0"/></nodes>\n'
    )
    (folder / "road.edg.xml").write_text(
        f'<edges><edge id="road" from="a" to="b" numLanes="{LANES}" width="{LANE_WIDTH_M}" speed="40"/>'
        "</edges>\n"
    )
    netconvert = Path(sumo.SUMO_HOME) / "bin" / "netconvert"
    subprocess.run(
        [
            str(netconvert),
            "-n",
            "road.nod.xml",
            "-e",
            "road.edg.xml",
            "-o",
            "road.net.xml",
            "--no-turnarounds",
        ],
        cwd=folder,
        check=True,
        capture_output=True,
    )
    x_m, lane, speed = placements(seed, vehicles)
    checks = ' insertionChecks="none"' if all_at_start else ""
    vehicles = "\n".join(
        f'  <vType id="t{i}" length="4.5" minGap="0.1" tau="0.05" decel="9" emergencyDecel="9" '
        f'maxSpeed="{v:.3f}" speedDev="0" sigma="0"/>\n'
        f'  <vehicle id="v{i:03d}" type="t{i}" depart="0" departPos="{x:.2f}" departLane="{k}" '
        f'departSpeed="{v:.3f}" route="r"{checks}/>'
        for i, (x, k, v) in enumerate(zip(x_m, lane, speed, strict=True))
    )
    (folder / "road.rou.xml").write_text(f'<routes>\n  <route id="r" edges="road"/>\n{vehicles}\n</routes>\n')
    cfg = folder / "road.sumocfg"
    cfg.write_text(
        '<configuration><input><net-file value="road.net.xml"/><route-files value="road.rou.xml"/></input>'
        '<time><step-length value="0.1"/></time></configuration>\n'
    )
    return cfg


def desim_pdr(messages_path: Path, n_bins: int) -> tuple[np.ndarray, np.ndarray]:
    """(candidates, delivered) per 50 m bin of the BSMs generated after the warm-up."""
    m = pq.read_table(messages_path, columns=["event", "cls", "relay", "t_gen_s", "distance_m", "outcome"])
    m = m.to_pandas()
    rx = m[(m.event == "rx") & (m.cls == "bsm") & (m.relay == "") & (m.t_gen_s >= WARMUP_S - 1e-9)]
    bins = np.minimum((rx.distance_m.to_numpy() // BIN_M).astype(int), n_bins)
    candidates = np.bincount(bins, minlength=n_bins + 1)[:n_bins]
    delivered = np.bincount(bins, weights=(rx.outcome == "delivered").to_numpy(), minlength=n_bins + 1)[
        :n_bins
    ]
    return candidates, delivered


def compare(
    name: str,
    folder: Path,
    seed: int,
    extra: list[str],
    reference_path: Path | None = None,
    vehicles: int = VEHICLES,
    loss: list[str] | None = None,
    all_at_start: bool = False,
) -> list[dict]:
    """Run desim on the twin with the settings of one reference file (default: the shipped `name`.json
    with its LOSS_MODELS entry and 100 vehicles); one row per 50 m bin. `all_at_start`: build_twin's."""
    reference_path = reference_path or REFERENCE / f"{name}.json"
    reference = json.loads(reference_path.read_text())["pdr_by_distance"]
    (folder / name).mkdir(parents=True, exist_ok=True)
    cfg = build_twin(folder / name, seed, vehicles, all_at_start)
    loss = LOSS_MODELS[name] if loss is None else loss
    overrides = [*NS3_SETTINGS, *loss, f"simulation.duration_s={DURATION_S}"]
    if all_at_start:
        overrides.append("sumo.collision_action='none'")  # ns-3's nodes never collide
    config, _ = load_scenario(str(cfg), [*overrides, f"simulation.seed={seed}", *extra])
    run = folder / name / "run"
    run_one(config, run, overwrite=True)
    candidates, delivered = desim_pdr(run / "messages.parquet", len(reference))
    rows = []
    for ref, n, k in zip(reference, candidates, delivered, strict=True):
        pdr = float(k / n) if n else float("nan")
        row = {
            "file": name,
            "bin_start_m": ref["bin_start_m"],
            "ns3_pdr": ref["pdr"],
            "desim_pdr": round(pdr, 4),
        }
        rows.append(row | {"desim_candidates": int(n), "diff": round(pdr - ref["pdr"], 4)})
    return rows


def plot(rows: list[dict], path: Path) -> None:
    names = list(dict.fromkeys(r["file"] for r in rows))
    fig = new_figure(7.0, 3.2)
    axes = fig.subplots(1, len(names), sharey=True)
    for ax, name in zip(np.atleast_1d(axes), names, strict=True):
        r = [x for x in rows if x["file"] == name]
        centre = [x["bin_start_m"] + BIN_M / 2 for x in r]
        ax.plot(centre, [x["ns3_pdr"] for x in r], "k-", label="ns-3.37")
        ax.plot(centre, [x["desim_pdr"] for x in r], "o", ms=3, label="desim")
        ax.set_title(name, fontsize=8)
        ax.set_xlabel("distance (m)")
    np.atleast_1d(axes)[0].set_ylabel("PDR")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "validation_ns3")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--set", action="append", default=[], help="extra desim --set overrides")
    parser.add_argument("--reference", type=Path, help="an ns3_road.cc output instead of the shipped two")
    parser.add_argument("--vehicles", type=int, default=VEHICLES, help="vehicles of --reference's run")
    parser.add_argument("--loss", choices=["tworay", "logdistance_nakagami"], help="--reference's loss chain")
    parser.add_argument("--exponent", type=float, default=2.0, help="LogDistance exponent of --reference")
    parser.add_argument("--all-at-start", action="store_true", help="every vehicle from the first step")
    parser.add_argument(
        "--write-placements", type=Path, help="write the twin's placements (ns3_road.cc) and stop"
    )
    args = parser.parse_args(argv)
    if args.write_placements is not None:
        write_placements(args.write_placements, args.seed, args.vehicles)
        return 0
    if args.reference is not None and args.loss is None:
        parser.error("--reference needs --loss")
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        if args.reference is None:
            rows = [
                row
                for name in LOSS_MODELS
                for row in compare(name, Path(tmp), args.seed, args.set, all_at_start=args.all_at_start)
            ]
        else:
            loss = loss_settings(args.loss, args.exponent)
            rows = compare(
                args.reference.stem,
                Path(tmp),
                args.seed,
                args.set,
                args.reference,
                args.vehicles,
                loss,
                args.all_at_start,
            )
    names = list(dict.fromkeys(r["file"] for r in rows))
    with (args.out / "pdr_vs_ns3.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, args.out / "pdr_vs_ns3.png")
    worst = {
        name: max(abs(r["diff"]) for r in rows if r["file"] == name and r["desim_candidates"])
        for name in names
    }
    (args.out / "pdr_vs_ns3.json").write_text(
        json.dumps({"max_abs_diff": worst, "bins": rows}, indent=1) + "\n"
    )
    for r in rows:
        pdrs = f"ns-3 {r['ns3_pdr']:.3f}  desim {r['desim_pdr']:.3f}  {r['diff']:+.3f}"
        print(f"{r['file']:28s} {r['bin_start_m']:5d} m  {pdrs}")
    print(json.dumps({"max_abs_diff": worst}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
