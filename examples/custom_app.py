"""A custom application: a speed advisory. Every 2 s each connected vehicle broadcasts its speed on the
control channel, at its own phase of the 2 s (vehicles sending at the same instant would start in the
same EDCA slot and collide); a receiver that hears a vehicle ahead (within 200 m, same direction)
going more than 5 m/s slower eases off to that speed over 4 s. Run it with desim.run(applications=[...]):

    python examples/custom_app.py        # from the project root
"""

import math
import struct
import zlib

import pyarrow as pa

import desim
from desim.apps import Application, MessageClass
from desim.roles import Role

ADVISORY = struct.Struct("<4f")  # x_m, y_m, heading_rad, speed_mps


class SpeedAdvisory(Application):
    name = "advisory"
    period_steps = 20  # every 2 s at the 0.1 s SUMO step
    message_classes = (MessageClass("advisory", channel="cch", access_category="AC_BE"),)
    subscribes = ("advisory",)

    def __init__(self, range_m: float = 200.0, slower_mps: float = 5.0):
        self.range_m, self.slower_mps, self.eased = range_m, slower_mps, 0

    def started(self, ctx) -> None:
        self.log = ctx.table("eased", {"t_s": pa.float64(), "vehicle": pa.string(), "to_mps": pa.float64()})

    def on_step(self, ctx, t_s: float) -> None:
        step = round(t_s / 0.1)
        for vid in ctx.vehicles(Role.AV, Role.CONNECTED):
            if (step + zlib.crc32(vid.encode())) % self.period_steps:
                continue  # not this vehicle's phase
            s = ctx.state(vid)
            ctx.send("advisory", vid, ADVISORY.pack(s.x_m, s.y_m, s.heading_rad, s.speed_mps))

    def on_message(self, ctx, message) -> None:
        me = ctx.state(message.receiver_id)
        if me is None:
            return
        x_m, y_m, heading_rad, speed_mps = ADVISORY.unpack(message.value)
        dx, dy = x_m - me.x_m, y_m - me.y_m
        ahead = dx * math.cos(me.heading_rad) + dy * math.sin(me.heading_rad) > 0
        same_way = abs(math.remainder(heading_rad - me.heading_rad, math.tau)) < math.radians(30)
        if (
            ahead
            and same_way
            and math.hypot(dx, dy) <= self.range_m
            and me.speed_mps - speed_mps > self.slower_mps
        ):
            ctx.slow_down(me.vehicle_id, speed_mps, 4.0)
            self.eased += 1
            self.log.append(t_s=ctx.now_s, vehicle=me.vehicle_id, to_mps=speed_mps)

    def finished(self, ctx) -> dict[str, object]:
        return {"eased": self.eased}


if __name__ == "__main__":
    run = desim.run(
        "lane_change/setting1",
        duration_s=60,
        set={"roles.connected_share": 0.5},
        applications=[SpeedAdvisory()],
    )
    print(run.path, run.summary["advisory_eased"], len(run.table("advisory_eased")))
