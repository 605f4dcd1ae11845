"""A radio study from Python: PDR against distance on lane-change setting 1 for three transmit powers.

    python examples/radio_study.py            # from the project root; writes runs/radio_study/pdr.png

Each power is one 60 s run with the same seed (same traffic), 75 % of the vehicles connected (the
built-in setting has AVs only as senders: too few in its first minute); PDR per 50 m bin comes from the run's
online aggregate `reception_counts` (every candidate BSM reception on the control channel).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import desim  # noqa: E402

POWERS_DBM = (10, 20, 23)  # 20 dBm: SAE J2945/1 default; 23 dBm: a class C device
OUT = Path("runs/radio_study")


def pdr_by_distance(run: desim.Run):
    """(bin centre m, PDR) of direct real BSMs on DSRC, from reception_counts."""
    counts = run.table("reception_counts")
    bsm = counts[(counts.cls == "bsm") & ~counts.simulated & (counts.path == "dsrc") & (counts.relay == "")]
    bsm = bsm.dropna(subset=["distance_lo_m"])
    total = bsm.groupby("distance_lo_m")["count"].sum()
    delivered = bsm[bsm.outcome == "delivered"].groupby("distance_lo_m")["count"].sum()
    pdr = (delivered.reindex(total.index, fill_value=0) / total).sort_index()
    return pdr.index + 25.0, pdr.to_numpy()


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    for power in POWERS_DBM:
        run = desim.run(
            "lane_change/setting1",
            seed=1,
            duration_s=60,
            set={"radio.cch.tx_power_dbm": power, "roles.connected_share": 0.75},  # most vehicles send BSMs
            out=OUT / f"power{power}",
            overwrite=True,
        )
        x_m, pdr = pdr_by_distance(run)
        ax.plot(x_m, pdr, marker=".", label=f"{power} dBm (pdr_cch {run.summary['pdr_cch']})")
    ax.set(xlabel="distance (m)", ylabel="BSM PDR", title="lane_change/setting1, 60 s", ylim=(0, 1.05))
    ax.legend()
    fig.savefig(OUT / "pdr.png", dpi=120, bbox_inches="tight")
    print(f"wrote {OUT / 'pdr.png'}")


if __name__ == "__main__":
    main()
