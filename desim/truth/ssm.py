"""Conflicts from SUMO's SSM device: every vehicle pair whose time to collision fell below the threshold.

SUMO writes its SSM log (XML) into the run folder while it runs; after the run the log becomes
the `conflicts` table (ego, foe, begin_s, end_s, min_ttc_s, min_ttc_time_s, x_m, y_m) and is
removed (its header carries a wall-clock date). Each conflict is reported by both vehicles
(ego/foe swapped); `conflicts` in the summary counts distinct pairs.
"""

from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pyarrow as pa

from desim.config import TruthSection

SSM_FILE = "ssm.xml"
CONFLICTS_SCHEMA = {
    "ego": pa.string(),
    "foe": pa.string(),
    "begin_s": pa.float64(),
    "end_s": pa.float64(),
    "min_ttc_s": pa.float64(),
    "min_ttc_time_s": pa.float64(),
    "x_m": pa.float64(),
    "y_m": pa.float64(),
}


def ssm_args(truth: TruthSection, folder: Path) -> list[str]:
    """SUMO options of the SSM device: TTC for every vehicle, conflicts below the threshold."""
    if truth.conflicts != "ssm":
        return []
    return [
        "--device.ssm.probability",
        "1",
        "--device.ssm.measures",
        "TTC",
        "--device.ssm.thresholds",
        f"{truth.ttc_threshold_s:g}",
        "--device.ssm.trajectories",
        "false",
        "--device.ssm.file",
        str(folder / SSM_FILE),
    ]


class ConflictLog:
    """Turns the SSM log into the `conflicts` table and the min_ttc_s / conflicts summary keys."""

    def __init__(self, *, enabled: bool, folder, table, begin_s: float = 0.0):
        """`folder`: the run folder SUMO writes its SSM log into; `table`: the `conflicts` table; `begin_s`:
        SUMO's time at the run's t = 0 (the log is on SUMO's clock, the table on the run's)."""
        self.enabled, self.begin_s = enabled, begin_s
        self.path = folder / SSM_FILE
        self.table = table
        self.min_ttc_s: float | None = None
        self.pairs = 0

    def finish(self) -> None:
        if not self.enabled or not self.path.is_file():
            return
        rows = []
        for conflict in ElementTree.parse(self.path).getroot().iter("conflict"):
            ttc = conflict.find("minTTC")
            if ttc is None or ttc.get("value") in (None, "NA"):
                continue
            x, y = (float(v) for v in ttc.get("position", "nan,nan").split(",")[:2])
            rows.append(
                (
                    conflict.get("ego"),
                    conflict.get("foe"),
                    float(conflict.get("begin")) - self.begin_s,
                    float(conflict.get("end")) - self.begin_s,
                    float(ttc.get("value")),
                    float(ttc.get("time")) - self.begin_s,
                    x,
                    y,
                )
            )
        for row in rows:
            self.table.append(**dict(zip(CONFLICTS_SCHEMA, row, strict=True)))
        self.pairs = len({frozenset((r[0], r[1])) for r in rows})
        self.min_ttc_s = float(np.min([r[4] for r in rows])) if rows else None
        self.path.unlink()

    def summary(self) -> dict[str, object]:
        return {"min_ttc_s": self.min_ttc_s, "conflicts": self.pairs}
