"""The EEBL study: scenarios/studies/sweep_eebl.toml (braking event, with and without EEBL, 10 paired
repetitions), then the paired comparison of collisions, conflicts (TTC < 3 s) and min TTC.

    python examples/eebl_study.py [SWEEP_FOLDER]     # from the project root; default runs/sweep_eebl

Complete runs already in the folder are kept (desim sweep skips them).
"""

import sys

import numpy as np
import pandas as pd

from desim.experiment.executors import run_sweep

SWEEP = "scenarios/studies/sweep_eebl.toml"
MEASURES = ("collisions", "conflicts", "min_ttc_s")


def paired(table: pd.DataFrame) -> pd.DataFrame:
    """One row per repetition: each measure without and with EEBL (min TTC > 3 s, no conflict, is NaN)."""
    table = table.assign(eebl=table["eebl_warnings_sent"].notna())
    wide = table.pivot(index="repetition", columns="eebl", values=list(MEASURES))
    wide.columns = [f"{m}_{'eebl' if e else 'none'}" for m, e in wide.columns]
    return wide.astype(float)


def describe(wide: pd.DataFrame) -> str:
    lines = [f"{len(wide)} paired repetitions"]
    for m in MEASURES:
        none, eebl = wide[f"{m}_none"], wide[f"{m}_eebl"]
        both = none.notna() & eebl.notna()
        diff = (eebl - none)[both]
        half = 1.96 * diff.std(ddof=1) / np.sqrt(max(len(diff), 1))
        lower, higher = (eebl < none)[both].sum(), (eebl > none)[both].sum()
        lines.append(
            f"{m}: without {none.mean():.2f} (n={none.notna().sum()}), with {eebl.mean():.2f} "
            f"(n={eebl.notna().sum()}); paired difference {diff.mean():+.2f} ± {half:.2f} "
            f"(95 % CI, n={len(diff)}); with < without in {lower}, > in {higher}"
        )
    return "\n".join(lines)


def main() -> None:
    out = sys.argv[1] if len(sys.argv) > 1 else "runs/sweep_eebl"
    table = run_sweep(SWEEP, out, executor="serial")
    wide = paired(table)
    print(wide.round(2).to_string())
    print(describe(wide))


if __name__ == "__main__":
    main()
