"""Collisions from SUMO's own detection (junctions included when sumo.check_junctions is on).

With collision_action "warn" SUMO reports a pair again at every step while the vehicles overlap;
a pair is counted once, at its first report.
"""

import dataclasses

import pyarrow as pa

from desim.sumo.bridge import StepData

COLLISIONS_SCHEMA = {
    "time_s": pa.float64(),
    "collider": pa.string(),
    "victim": pa.string(),
    "kind": pa.string(),
    "lane": pa.string(),
    "collider_speed_mps": pa.float64(),
    "victim_speed_mps": pa.float64(),
}


class CollisionLog:
    """Step hook writing the `collisions` table."""

    def __init__(self, table):
        """`table`: recorder.table("collisions", COLLISIONS_SCHEMA)."""
        self.table = table
        self._seen: set[tuple[str, str]] = set()

    def on_step(self, data: StepData) -> None:
        for c in data.collisions:
            pair = (c.collider, c.victim)
            if pair in self._seen:
                continue
            self._seen.add(pair)
            row = dataclasses.asdict(c)
            row["time_s"] = row.pop("t_s")
            self.table.append(**row)

    def summary(self) -> dict[str, int]:
        return {"collisions": len(self._seen)}
