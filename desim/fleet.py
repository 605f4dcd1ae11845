"""The fleet of a run: roles and behaviour drawn at departure, the `vehicles` table, role counts."""

import pyarrow as pa

from desim.roles import Role, RoleAssigner
from desim.sumo.stepper import Departure

VEHICLES_SCHEMA = {
    "vehicle_id": pa.string(),
    "type_id": pa.string(),
    "role": pa.string(),
    "bad_sensor": pa.bool_(),
    "stop_runner": pa.bool_(),
    "length_m": pa.float64(),
    "width_m": pa.float64(),
    "depart_s": pa.float64(),
    "arrive_s": pa.float64(),
}


class Fleet:
    """Gives each departing vehicle its role, sensor class and stop-sign behaviour (the stepper's
    `Assigner`), and keeps one `vehicles` row per vehicle."""

    def __init__(self, assigner: RoleAssigner, stop_runner_share: float, streams, bridge, table):
        self.assigner, self.stop_runner_share = assigner, stop_runner_share
        self.streams, self.bridge, self.table = streams, bridge, table
        self._rows: dict[str, dict] = {}

    def assign(self, vehicle_id: str, t_s: float, described: dict[str, object]) -> Departure:
        role, bad = self.assigner.assign(vehicle_id)
        runner = bool(self.streams.fresh(f"stop_runner/{vehicle_id}").random() < self.stop_runner_share)
        if runner:
            self.bridge.run_stop_signs(vehicle_id)
        departure = Departure(
            vehicle_id=vehicle_id,
            t_s=t_s,
            type_id=described["type_id"],
            length_m=described["length_m"],
            width_m=described["width_m"],
            role=role,
            bad_sensor=bad,
            stop_runner=runner,
        )
        self._rows[vehicle_id] = {
            "vehicle_id": vehicle_id,
            "type_id": departure.type_id,
            "role": role.name.lower(),
            "bad_sensor": bad,
            "stop_runner": runner,
            "length_m": departure.length_m,
            "width_m": departure.width_m,
            "depart_s": t_s,
            "arrive_s": None,
        }
        return departure

    def on_arrival(self, vehicle_id: str, t_s: float) -> None:
        if vehicle_id in self._rows:
            self._rows[vehicle_id]["arrive_s"] = t_s

    def finish(self) -> None:
        """Write one row per vehicle that departed (arrive_s is null if it was still driving)."""
        for row in self._rows.values():
            self.table.append(**row)

    def summary(self) -> dict[str, int]:
        rows = self._rows.values()
        count = {r: sum(1 for row in rows if row["role"] == r.name.lower()) for r in Role}
        return {
            "vehicles_total": len(self._rows),
            "vehicles_av": count[Role.AV],
            "vehicles_connected": count[Role.CONNECTED],
            "vehicles_legacy": count[Role.LEGACY],
            "vehicles_bad_sensor": sum(1 for row in rows if row["bad_sensor"]),
            "vehicles_stop_runner": sum(1 for row in rows if row["stop_runner"]),
        }
