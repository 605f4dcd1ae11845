"""The fleet of a run: roles and behaviour drawn at departure, the `vehicles` table, role counts."""

import pyarrow as pa

from desim.roles import Role, RoleAssigner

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
    """Departure hook giving each vehicle its role, sensor class and stop-sign behaviour."""

    def __init__(self, ctx):
        roles = ctx.config.roles
        self.kernel, self.bridge = ctx.kernel, ctx.bridge
        quota_ids = ctx.planned_ids if roles.assignment == "quota" else None
        self.assigner = RoleAssigner(
            roles.av_share, roles.connected_share, roles.bad_sensor_share, self.kernel.rng, quota_ids
        )
        self.stop_runner_share = ctx.config.traffic.stop_runner_share
        self.table = ctx.recorder.table("vehicles", VEHICLES_SCHEMA)
        self._rows: dict[str, dict] = {}
        ctx.stepper.departure_hooks.append(self.on_departure)
        ctx.stepper.arrival_hooks.append(self.on_arrival)

    def on_departure(self, vehicle_id: str, static: dict) -> dict:
        role, bad = self.assigner.assign(vehicle_id)
        runner = bool(self.kernel.rng.fresh(f"stop_runner/{vehicle_id}").random() < self.stop_runner_share)
        if runner:
            self.bridge.run_stop_signs(vehicle_id)
        self._rows[vehicle_id] = {
            "vehicle_id": vehicle_id,
            "type_id": static["type_id"],
            "role": role.name.lower(),
            "bad_sensor": bad,
            "stop_runner": runner,
            "length_m": static["length_m"],
            "width_m": static["width_m"],
            "depart_s": self.kernel.now,
            "arrive_s": None,
        }
        return {"role": int(role), "bad_sensor": bad}

    def is_stop_runner(self, vehicle_id: str) -> bool:
        """Whether a departed vehicle ignores stop signs (False for one not seen)."""
        return bool(self._rows.get(vehicle_id, {}).get("stop_runner", False))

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
