"""User applications in real SUMO: their own messages over DSRC and cellular (in messages.parquet with
their class), delivered to on_message; summary keys and tables; vehicle commands; one-line failures."""

import pyarrow as pa
import pytest

import desim
from desim.apps import Application, MessageClass
from desim.roles import Role

SHORT = {
    "simulation.duration_s": 25,
    "demand.vehicles": 12,
    "demand.depart_window_s": 10,
    "roles.av_share": 0.5,
}


class Ping(Application):
    """Every connected vehicle sends one ping per second on DSRC (AVs: service channel) and one over
    cellular, at its own tenth of the second (all at once they would collide); counts deliveries."""

    message_classes = (
        MessageClass("ping", path="dsrc", channel="sch", access_category="AC_BE"),
        MessageClass("ping_cell", path="cellular"),
    )
    subscribes = ("ping", "ping_cell")

    def __init__(self, size_bytes: int = 100):
        self.size_bytes, self.sent, self.got = size_bytes, 0, {"ping": 0, "ping_cell": 0}
        self.perceived_max = 0

    def started(self, ctx) -> None:
        self.log = ctx.table("log", {"t_s": pa.float64(), "receiver": pa.string(), "cls": pa.string()})

    def on_step(self, ctx, t_s: float) -> None:
        step = round(t_s * 10)
        for av in ctx.vehicles(Role.AV):
            seen = ctx.perceived(av)
            assert seen.xy_m.shape == seen.vel_mps.shape == (len(seen.from_fusion), 2)
            self.perceived_max = max(self.perceived_max, len(seen.from_fusion))
        for i, vid in enumerate(ctx.vehicles(Role.AV, Role.CONNECTED)):
            if (step + i) % 10 == 0:
                self.sent += ctx.send("ping", vid, b"hello", size_bytes=self.size_bytes)
                ctx.send("ping_cell", vid, b"hello")

    def on_message(self, ctx, message) -> None:
        assert message.value[:5] == b"hello" and message.t_s >= message.t_gen_s
        self.got[message.cls] += 1
        self.log.append(t_s=message.t_s, receiver=message.receiver_id, cls=message.cls)

    def finished(self, ctx) -> dict[str, object]:
        got = {"dsrc_rx": self.got["ping"], "cellular_rx": self.got["ping_cell"]}
        return {"sent": self.sent, **got, "perceived_max": self.perceived_max}


class Stopper(Application):
    """At 12 s the first vehicle that is not an AV (desim's control loop drives those) is stopped."""

    def __init__(self):
        self.vehicle = ""

    def on_step(self, ctx, t_s: float) -> None:
        humans = ctx.vehicles(Role.CONNECTED, Role.LEGACY)
        if not self.vehicle and t_s >= 12.0 and humans:
            self.vehicle = humans[0]
            ctx.stop(self.vehicle, duration_s=2.0)

    def finished(self, ctx) -> dict[str, object]:
        state = ctx.state(self.vehicle)
        return {"speed_mps": None if state is None else state.speed_mps}


class Broken(Application):
    def on_message(self, ctx, message) -> None:
        raise ZeroDivisionError("boom\nsecond line")

    subscribes = ("bsm",)


def test_an_application_sends_and_receives_its_own_messages_over_dsrc_and_cellular(tmp_path):
    every_reception = {**SHORT, "output.receptions": "all"}  # rx rows compared with the app's counts
    run = desim.run(
        "lane_change/setting1",
        seed=2,
        set=every_reception,
        out=tmp_path / "run",
        applications=[Ping(), Stopper()],
    )
    s = run.summary
    assert s["ping_sent"] > 10 and s["ping_dsrc_rx"] > 0 and s["ping_cellular_rx"] > 0
    assert s["ping_perceived_max"] >= 1  # AVs perceive other vehicles
    assert s["stopper_speed_mps"] is not None and s["stopper_speed_mps"] < 0.5
    messages = run.table("messages", columns=["cls", "path", "event", "channel", "payload_bytes", "outcome"])
    tx = messages[(messages.event == "tx") & messages.cls.isin(["ping", "ping_cell"])]
    assert set(tx.cls) == {"ping", "ping_cell"} and (tx[tx.cls == "ping"].channel == 172).all()
    assert (tx[tx.cls == "ping"].payload_bytes == 100).all() and (
        tx[tx.cls == "ping_cell"].path == "cellular"
    ).all()
    delivered = messages[(messages.event == "rx") & (messages.outcome == "delivered")]
    assert (delivered.cls == "ping").sum() == s["ping_dsrc_rx"]
    assert len(run.table("ping_log")) == s["ping_dsrc_rx"] + s["ping_cellular_rx"]


def test_an_application_from_the_scenario_toml_with_a_bad_parameter_is_one_config_line():
    with pytest.raises(desim.ConfigError, match=r"applications\[0\].*Eebl.*unexpected keyword.*parameters:"):
        desim.api.scenario_config(
            "lane_change/setting1", set={"applications": [{"class": "examples.eebl:Eebl", "bogus": 1}]}
        )
    with pytest.raises(desim.ConfigError, match="cannot import"):
        desim.api.scenario_config("lane_change/setting1", set={"applications": [{"class": "nope.mod:X"}]})


def test_an_application_that_raises_is_one_line_naming_it_and_its_hook_and_leaves_no_folder(tmp_path):
    with pytest.raises(desim.ApplicationError) as failure:
        desim.run("lane_change/setting1", set=SHORT, out=tmp_path / "run", applications=[Broken()])
    assert str(failure.value) == "application broken: on_message raised ZeroDivisionError: boom"
    assert list(tmp_path.iterdir()) == []
