"""Where every vehicle was, once per second (`output.positions_hz`), at the instants AVs evaluate fusion
(`positions` table).

Rows are written at the SUMO steps at whole seconds (k / positions_hz) + `fusion.evaluation_delay_s`
(0.1 s by default),
so an FN event in `detections` finds every vehicle's true pose at its own instant (the report's
top-view snapshot). Centre positions in SUMO's network frame, heading counter-clockwise from +x.
"""

import pyarrow as pa

POSITIONS_SCHEMA = {
    "t_s": pa.float64(),
    "vehicle_id": pa.string(),
    "x_m": pa.float64(),
    "y_m": pa.float64(),
    "heading_rad": pa.float64(),
    "speed_mps": pa.float64(),
}


class PositionLog:
    """Step hook writing the `positions` table (wired unless output.positions = false)."""

    def __init__(self, *, world, offset_s: float, step_length_s: float, table, hz: float = 1.0):
        """`offset_s`: fusion.evaluation_delay_s; `table`: recorder.table("positions", POSITIONS_SCHEMA);
        `hz`: rows per second (output.positions_hz), at the SUMO steps nearest to k / hz + offset_s."""
        self.world, self.offset_s, self.table, self.hz = world, offset_s, table, hz
        self.half_step_s = step_length_s / 2

    def on_step(self, data) -> None:
        t_s = data.states.t_s
        k = (t_s - self.offset_s) * self.hz
        if abs(k - round(k)) > self.half_step_s * self.hz or not self.world.n:
            return
        w = self.world
        self.table.extend(
            t_s=t_s,
            vehicle_id=list(w.ids),
            x_m=w.x_m,
            y_m=w.y_m,
            heading_rad=w.heading_rad,
            speed_mps=w.speed_mps,
        )
