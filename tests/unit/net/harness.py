"""A DSRC medium over a hand-placed World (no SUMO): devices stand still where the test puts them."""

import numpy as np

from desim.config import ChannelSection, ModelSpec
from desim.kernel import Kernel
from desim.net.batches import Aired
from desim.net.cca import Cca
from desim.net.devices import CONTINUOUS, DeviceTable
from desim.net.edca import EdcaMac
from desim.net.engine import ChannelEngine, serves
from desim.net.frames import Frame, Message
from desim.net.mac import ChannelMac
from desim.net.medium import Channel, Medium
from desim.world import VehicleStates, World


def channel_cfg(number=178, **overrides) -> ChannelSection:
    """A channel with free-space loss and no randomness unless the test asks for it."""
    base = dict(
        number=number,
        pathloss=ModelSpec(type="free_space"),
        shadowing=ModelSpec(type="no_shadowing"),
        fading=ModelSpec(type="no_fading"),
        reception=ModelSpec(type="sinr", sensitivity_dbm=-92.0),
    )
    return ChannelSection(**{**base, **overrides})


def moving_devices(n: int, rng, *, road_m: float = 10_000.0, accel_mps2=(-9.0, 3.0), sch=None) -> DeviceTable:
    """n vehicles on road_m x 40 m at random headings and speeds 0-40 m/s (a tenth standing), accelerating
    or braking uniformly in accel_mps2 (some stop within the step); `sch(i)`: whether device i has a
    service-channel radio (default: all)."""
    world = World()
    ids = [f"v{i}" for i in range(n)]
    for vid in ids:
        world.depart(vid, length_m=4.5, width_m=1.8)
    speed = rng.uniform(0.0, 40.0, n)
    speed[: n // 10] = 0.0
    world.update(
        VehicleStates(
            0.0,
            ids,
            np.column_stack((rng.uniform(0, road_m, n), rng.uniform(-20, 20, n))),
            rng.uniform(0, 360, n),
            speed,
            rng.uniform(*accel_mps2, n),
            np.zeros(n, np.int16),
            ["e_0"] * n,
            np.zeros(n),
        )
    )
    devices = DeviceTable(world)
    for i, vid in enumerate(ids):
        devices.add(vid, 0.0, True if sch is None else sch(i), CONTINUOUS)
    return devices


class Harness:
    def __init__(
        self,
        positions_m,
        access=None,
        cch=None,
        sch=None,
        seed=1,
        length_m=0.0,
        *,
        mac="legacy",
        engine=False,
    ):
        """`mac`: "legacy" (desim.net.mac) or "edca" / "dcf" (desim.net.edca with that contention; with
        `engine`, desim.net.engine's compiled channel instead)."""
        self.engine = engine
        self.kernel = Kernel(seed)
        self.world = World()
        n = len(positions_m)
        self.ids = [f"d{i}" for i in range(n)]
        for vid in self.ids:
            self.world.depart(vid, length_m=length_m, width_m=1.8)
        self.world.update(
            VehicleStates(
                0.0,
                self.ids,
                np.asarray(positions_m, float) + [length_m / 2, 0.0],
                np.full(n, 90.0),
                np.zeros(n),
                np.zeros(n),
                np.zeros(n, np.int16),
                ["e_0"] * n,
                np.zeros(n),
            )
        )
        self.devices = DeviceTable(self.world)
        access = access or [CONTINUOUS] * n
        for vid, mode in zip(self.ids, access, strict=True):
            self.devices.add(vid, 0.0, True, mode)
        rng = self.kernel.rng
        self.channels = {
            "cch": Channel("cch", cch or channel_cfg(178), rng.stream("cch")),
            "sch": Channel("sch", sch or channel_cfg(172), rng.stream("sch")),
        }
        self.ended = []
        self.cca = Cca.of_channels(self.channels) if mac != "legacy" else None
        self.medium = Medium(self.kernel, self.devices, self.channels, self, cca=self.cca)
        self.drops = []
        self.seq = np.zeros(1, np.int64)  # the engines' quiet frames in end order (desim.net.dsrc)
        self.macs = {k: self._mac(k, mac, rng.stream(f"mac.{k}")) for k in ("cch", "sch")}
        self._ids = 0

    def _mac(self, kind, mac, rng):
        if mac == "legacy":
            return ChannelMac(self.kernel, self.medium, kind, rng, queue_limit=4, tap=self)
        sense = self.cca.sense[kind]
        if self.engine and serves(self.channels[kind], self.kernel, ("continuous",)):
            served = ChannelEngine(
                self.kernel, self.medium, kind, rng, sense=sense, queue_limit=4, tap=self, contention=mac,
                seq=self.seq,
            )  # fmt: skip
            self.kernel.engines.append(served)
            return served
        sense.listener = EdcaMac(
            self.kernel, self.medium, kind, rng, sense=sense, queue_limit=4, tap=self, contention=mac
        )
        return sense.listener

    def put(self, record) -> None:
        """The medium's ended frames (Aired) and the MACs' queue drops (Transmitted) land here."""
        if isinstance(record, Aired):
            self.ended.append((record, record.outcome, record.sinr_db))
        else:
            self.drops.append(record)

    def frame(self, sender: int, channel="cch", mpdu_bytes=100, ac="AC_VO") -> Frame:
        self._ids += 1
        message = Message(self._ids, "bsm", self.ids[sender], self.kernel.now, b"x" * 10)
        return Frame(message, sender, channel, ac, mpdu_bytes, self.kernel.now)

    def transmit_at(self, t_s, sender, channel="cch", mpdu_bytes=100, duration_s=None):
        """Put a frame on the air at t_s directly (no MAC)."""
        from radio_models import airtime_s

        rate = self.channels[channel].cfg.rate_mbps
        duration_s = duration_s if duration_s is not None else float(airtime_s(mpdu_bytes, rate))

        def go(_e):
            self.medium.start(self.frame(sender, channel, mpdu_bytes), duration_s)

        self.kernel.at(t_s).callbacks.append(go)

    def outcomes(self, tx_index=0) -> dict[str, str]:
        """receiver id -> outcome name of the tx_index-th finished transmission."""
        from desim.net.frames import OUTCOMES

        tx, outcome, _ = self.ended[tx_index]
        return {self.ids[d]: OUTCOMES[o] for d, o in zip(tx.candidates, outcome, strict=True)}
