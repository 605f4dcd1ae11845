"""The `positions` table at a rate other than 1 Hz (output.positions_hz), for a smooth replay (desim view).

Same rows as desim.truth.positions.PositionLog (its schema, its offset), at the SUMO steps nearest to
k / positions_hz + fusion.evaluation_delay_s instead of whole seconds + the offset.
"""

from desim.truth.positions import PositionLog


class PositionsAtRate(PositionLog):
    """Step hook writing `positions` every 1 / hz seconds (wired instead of PositionLog when hz != 1)."""

    def __init__(self, *, world, offset_s: float, step_length_s: float, hz: float, table):
        super().__init__(world=world, offset_s=offset_s, step_length_s=step_length_s, table=table)
        self.hz = hz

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
