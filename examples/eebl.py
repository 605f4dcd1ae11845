"""Electronic emergency brake light (EEBL, SAE J2945/1 style) as a desim application, and a braking event.

Eebl: a connected vehicle braking harder than `decel_threshold_mps2` broadcasts a warning (its position,
heading, speed and deceleration) on the DSRC control channel at AC_VO, at most 10 Hz. A connected
receiver within `range_m`, driving the same direction and behind the sender (the sender is ahead along
its heading, within 2 m laterally: in its lane), brakes at `reaction_decel_mps2` towards the sender's
speed at once, instead of waiting for its driver to see the brake lights (SUMO's action step, e.g. 1 s:
see scenarios/studies/eebl.toml).

HardBrake: the scripted event the study measures: at `at_s`, the vehicle on edge `edge` with the most
vehicles behind it in its lane brakes to a stop at `decel_mps2` (an emergency stop), stays stopped for
`hold_s`, then drives on.

    [[applications]]
    class = "examples.eebl:Eebl"
    decel_threshold_mps2 = 4.0
"""

import math
import struct

import pyarrow as pa

from desim.apps import Application, AppMessage, MessageClass
from desim.roles import Role

WARNING = struct.Struct("<5f")
"""x_m, y_m, heading_rad, speed_mps, decel_mps2 of the braking vehicle (20 bytes)."""
WARNING_BYTES = 38
"""Our choice: the size of a J2735 BSM Part 1 core (38 bytes, the BSM it would ride on carries the
eventHardBraking flag)."""
HARD_BRAKING_MPS2 = 4.0
"""SAE J2735 DE_VehicleEventFlags eventHardBraking: deceleration above 0.4 g (3.92 m/s^2); rounded to 4."""
SAME_DIRECTION_RAD = math.radians(45.0)
"""Receivers whose heading is within 45 degrees of the sender's are driving the same way (our choice)."""
IN_PATH_M = 2.0
"""The sender is in the receiver's path when its lateral offset is at most 2 m (half a 3.5-4 m lane:
our choice; J2945/1's EEBL warns for vehicles ahead in the host's lane)."""
WARNINGS_SCHEMA = {
    "t_s": pa.float64(),
    "sender": pa.string(),
    "receiver": pa.string(),
    "distance_m": pa.float64(),
    "latency_s": pa.float64(),
    "reacted": pa.bool_(),
}


class Eebl(Application):
    """EEBL warnings out when braking hard, earlier braking on the ones received (module docstring)."""

    message_classes = (
        MessageClass("eebl", path="dsrc", channel="cch", access_category="AC_VO", max_rate_hz=10),
    )
    subscribes = ("eebl",)

    def __init__(
        self,
        decel_threshold_mps2: float = HARD_BRAKING_MPS2,
        range_m: float = 300.0,
        reaction_decel_mps2: float = 3.0,
        react: bool = True,
    ):
        """`range_m`: receivers farther than this ignore the warning (J2945/1 EEBL: 300 m, our reading);
        `reaction_decel_mps2`: the receiver's pre-braking (3 m/s^2: firm, below the warning threshold, so a
        pre-braking vehicle does not warn in turn);
        `react`: False sends and records warnings but no receiver brakes (a baseline with the same
        radio traffic)."""
        self.decel_threshold_mps2, self.range_m = decel_threshold_mps2, range_m
        self.reaction_decel_mps2, self.react = reaction_decel_mps2, react
        self.sent = self.received = self.reactions = 0

    def started(self, ctx) -> None:
        self.table = ctx.table("warnings", WARNINGS_SCHEMA)

    def on_step(self, ctx, t_s: float) -> None:
        s = ctx.states()
        braking = (s["accel_mps2"] < -self.decel_threshold_mps2) & (s["role"] != int(Role.LEGACY))
        for row in braking.nonzero()[0]:
            payload = WARNING.pack(
                s["x_m"][row],
                s["y_m"][row],
                s["heading_rad"][row],
                s["speed_mps"][row],
                -s["accel_mps2"][row],
            )
            self.sent += ctx.send("eebl", s["vehicle_id"][row], payload, size_bytes=WARNING_BYTES)

    def on_message(self, ctx, message: AppMessage) -> None:
        me = ctx.state(message.receiver_id)
        if me is None:
            return
        self.received += 1
        x_m, y_m, heading_rad, speed_mps, _decel = WARNING.unpack(message.value[: WARNING.size])
        dx, dy = x_m - me.x_m, y_m - me.y_m
        distance_m = math.hypot(dx, dy)
        along_m = dx * math.cos(me.heading_rad) + dy * math.sin(me.heading_rad)
        lateral_m = abs(-dx * math.sin(me.heading_rad) + dy * math.cos(me.heading_rad))
        turn = abs(math.remainder(heading_rad - me.heading_rad, math.tau))
        in_path = along_m > 0 and lateral_m <= IN_PATH_M and turn <= SAME_DIRECTION_RAD
        relevant = distance_m <= self.range_m and in_path
        reacted = relevant and self.react and me.speed_mps > speed_mps
        if reacted:
            self.reactions += 1
            ctx.slow_down(me.vehicle_id, speed_mps, (me.speed_mps - speed_mps) / self.reaction_decel_mps2)
        self.table.append(
            t_s=message.t_s,
            sender=message.sender_id,
            receiver=message.receiver_id,
            distance_m=distance_m,
            latency_s=message.t_s - message.t_gen_s,
            reacted=reacted,
        )

    def finished(self, ctx) -> dict[str, object]:
        return {"warnings_sent": self.sent, "warnings_received": self.received, "reactions": self.reactions}


FOLLOWERS_M = 150.0
"""HardBrake chooses the vehicle with the most followers within 150 m in its lane (about 5 s at 30 m/s)."""


class HardBrake(Application):
    """At at_s a vehicle (given, or on `edge` with the most followers in its lane) stops hard, waits
    hold_s, then drives on."""

    name = "hard_brake"

    def __init__(
        self,
        at_s: float = 30.0,
        edge: str = "hw0",
        decel_mps2: float = 8.0,
        hold_s: float = 10.0,
        vehicle: str = "",
    ):
        """`decel_mps2`: 8 m/s^2, an emergency stop (0.8 g; passenger emergencyDecel in our vTypes is 9);
        `vehicle`: brake this vehicle (if it is in the network at at_s) instead of choosing one on `edge`,
        so that runs with and without an application brake the same vehicle (paired comparison)."""
        self.at_s, self.edge, self.decel_mps2, self.hold_s = at_s, edge, decel_mps2, hold_s
        self.vehicle, self.speed_mps, self.released = vehicle, 0.0, False
        self.braked = False

    def on_step(self, ctx, t_s: float) -> None:
        if not self.braked and t_s >= self.at_s:
            self._brake(ctx)
        elif self.braked and not self.released and t_s >= self.at_s + self.hold_s:
            self.released = True
            if ctx.state(self.vehicle) is not None:
                ctx.release(self.vehicle)

    def _brake(self, ctx) -> None:
        """Brake the vehicle on `edge` with the most vehicles behind it in its lane within FOLLOWERS_M."""
        if self.vehicle:
            chosen = ctx.state(self.vehicle)
            if chosen is not None:
                self._stop(ctx, chosen)
            return
        states = [ctx.state(v) for v in ctx.vehicles()]
        on_edge = [st for st in states if st.lane_id.rsplit("_", 1)[0] == self.edge]
        if not on_edge:
            return  # nobody there yet: try at the next step

        def followers(st) -> int:
            return sum(
                1
                for o in on_edge
                if o.lane_id == st.lane_id and 0 < st.lane_pos_m - o.lane_pos_m <= FOLLOWERS_M
            )

        self._stop(ctx, max(on_edge, key=lambda st: (followers(st), st.lane_pos_m)))

    def _stop(self, ctx, chosen) -> None:
        self.vehicle, self.speed_mps, self.braked = chosen.vehicle_id, chosen.speed_mps, True
        ctx.stop(self.vehicle, duration_s=max(self.speed_mps / self.decel_mps2, 0.1))

    def finished(self, ctx) -> dict[str, object]:
        return {"vehicle": self.vehicle if self.braked else "", "speed_mps": round(self.speed_mps, 3)}
