"""desim's slotted EDCA MAC against Bianchi's model of saturated broadcast: the share of transmissions
that collide (start in the same slot as another) for n stations all in range, each with a frame always
queued, next to P = 1 - (1 - tau)^(n - 1), tau = 2 / (W + 1), W = CWmin + 1 (Bianchi 2000 without
backoff doubling: broadcast has no ACK). The stations run on the real kernel, medium, CCA and MAC
(tests.unit.net.harness places them by hand, no SUMO). Writes `mac_bianchi.csv` and `.png` with 99 %
binomial intervals over one station's transmissions (the test tests/unit/net/test_edca.py checks them).

    .venv/bin/python -m benchmarks.validation.mac_bianchi [--out runs/validation_mac]   # from the root
"""

import argparse
import csv
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from scipy.stats import binom

from analysis.plotting import new_figure, save_figure
from radio_models.mac80211p import EDCA
from tests.unit.net.harness import Harness

ROOT = Path(__file__).resolve().parents[2]
CASES = [(2, "AC_BE", 1.5), (5, "AC_BE", 1.0), (10, "AC_BE", 0.8), (20, "AC_BE", 0.8)]
CASES += [(2, "AC_VO", 0.8), (5, "AC_VO", 0.4), (10, "AC_VO", 0.25), (20, "AC_VO", 0.2)]
"""(stations, access category, simulated seconds): at least 150 transmissions per station each."""


def bianchi_collision(n: int, ac: str) -> float:
    """Share of a saturated broadcast station's transmissions that collide [Bianchi, no doubling]."""
    w = EDCA[ac].cw_min + 1
    return 1 - (1 - 2 / (w + 1)) ** (n - 1)


def saturated_collision_share(n: int, ac: str, until_s: float) -> tuple[float, int]:
    """n stations on a 10 m circle, each with a frame always queued; (share of transmissions that
    start in the same slot as another's, transmissions per station)."""
    angle = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    h = Harness(np.column_stack((10 * np.cos(angle), 10 * np.sin(angle))), seed=11, mac="edca")
    mac, starts = h.macs["cch"], []
    record = h.put

    def put(item):
        record(item)
        if h.ended and h.ended[-1][0] is item:
            starts.append(round(item.t_start_s * 1e6))
            if h.kernel.now < until_s:  # keep the sender's queue non-empty
                mac.enqueue(h.frame(item.frame.device, ac=ac))

    h.put = put
    for d in range(n):
        for _ in range(2):
            h.kernel.at(0.001).callbacks.append(lambda _e, d=d: mac.enqueue(h.frame(d, ac=ac)))
    h.kernel.run()
    per_start = Counter(starts)
    collided = sum(k for k in per_start.values() if k > 1)
    return collided / len(starts), len(starts) // n


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "validation_mac")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n, ac, until_s in CASES:
        share, per_station = saturated_collision_share(n, ac, until_s)
        p = bianchi_collision(n, ac)
        low, high = binom.interval(0.99, per_station, p)
        rows.append(
            dict(
                stations=n,
                ac=ac,
                desim_share=round(share, 4),
                bianchi=round(p, 4),
                low_99=round(low / per_station, 4),
                high_99=round(high / per_station, 4),
                per_station=per_station,
            )
        )
    with (args.out / "mac_bianchi.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    fig = new_figure(4.5, 3.2)
    ax = fig.subplots()
    for ac, marker in (("AC_BE", "o"), ("AC_VO", "s")):
        r = [x for x in rows if x["ac"] == ac]
        n = [x["stations"] for x in r]
        ax.plot(n, [x["bianchi"] for x in r], "k-", lw=0.8)
        err = [[x["bianchi"] - x["low_99"] for x in r], [x["high_99"] - x["bianchi"] for x in r]]
        ax.errorbar(n, [x["bianchi"] for x in r], yerr=err, fmt="none", ecolor="0.6", capsize=2)
        ax.plot(n, [x["desim_share"] for x in r], marker, ms=4, label=f"desim {ac}")
    ax.set_xlabel("saturated stations")
    ax.set_ylabel("share of transmissions colliding")
    ax.legend(fontsize=7, title="line: Bianchi, bars: 99 %", title_fontsize=7)
    save_figure(fig, args.out / "mac_bianchi.png")
    for x in rows:
        inside = x["low_99"] <= x["desim_share"] <= x["high_99"]
        shares = f"desim {x['desim_share']:.3f}  Bianchi {x['bianchi']:.3f}"
        print(f"n={x['stations']:2d} {x['ac']}: {shares}  inside the 99 % interval: {bool(inside)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
