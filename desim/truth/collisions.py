"""Collisions from SUMO's own detection (junctions included when sumo.check_junctions is on).

With collision_action "warn" SUMO reports a pair again at every step while the vehicles overlap;
a pair is counted once, at its first report.
"""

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
            self.table.append(
                time_s=c.t_s,
                collider=c.collider,
                victim=c.victim,
                kind=c.kind,
                lane=c.lane,
                collider_speed_mps=c.collider_speed_mps,
                victim_speed_mps=c.victim_speed_mps,
            )

    def summary(self) -> dict[str, int]:
        return {"collisions": len(self._seen)}
