"""The DSRC path: a message becomes a frame of its class's channel (WAVE layer sizes), waits in its
device's MAC queue (desim.net.mac or desim.net.edca, by the channel's `mac`) and goes on the shared
medium (desim.net.medium), which hands the ended frame to the DSRC reception element."""

import numpy as np

from desim import messages
from desim.config import RadioSection
from desim.net import engine
from desim.net.batches import DsrcSend
from desim.net.cca import Cca
from desim.net.devices import DeviceTable
from desim.net.edca import EdcaMac
from desim.net.frames import Frame
from desim.net.mac import ChannelMac
from desim.net.medium import Channel, Medium

CLASS_CHANNEL = {"bsm": "cch", "superframe": "sch"}
PSID = {"bsm": messages.PSID_BSM, "superframe": messages.PSID_SUPERFRAME}


class DsrcPath:
    """put(DsrcSend): size the frame and queue it at the sending device's MAC on the class's channel."""

    def __init__(
        self, cfg: RadioSection, *, kernel, devices: DeviceTable, channels: dict[str, Channel], rngs, tap, out
    ):
        """`rngs`: the run's RngStreams (MAC backoffs from "radio.mac.<channel>"); `tap`: the recording
        tap (queue drops); `out`: the element that takes each ended frame (put(Aired))."""
        self.cfg, self.kernel, self.devices, self.channels = cfg, kernel, devices, channels
        self.ac = {"bsm": cfg.bsm_ac, "superframe": cfg.superframe_ac}
        self.class_channel, self.psid = dict(CLASS_CHANNEL), dict(PSID)
        self._mpdu_bytes: dict[tuple[str, int], int] = {}
        """(class, payload bytes) -> MPDU bytes: a run has few sizes."""
        edca = any(ch.cfg.mac == "edca" for ch in channels.values())
        self.cca = Cca.of_channels(channels) if edca else None
        self.medium = Medium(kernel, devices, channels, out, cca=self.cca)
        self._seq = np.zeros(1, np.int64)
        """Numbers the channel engines' quiet frames in end order (desim.net.engine)."""
        self.macs = {kind: self._mac(kind, ch, rngs, tap) for kind, ch in channels.items()}

    def _mac(self, kind: str, channel: Channel, rngs, tap):
        """The channel's MAC by its `mac` key: legacy (desim.net.mac) or edca (desim.net.edca)."""
        cfg, rng = channel.cfg, rngs.stream(f"radio.mac.{kind}")
        if cfg.mac == "legacy":
            return ChannelMac(self.kernel, self.medium, kind, rng, queue_limit=cfg.queue_limit, tap=tap)
        sense = self.cca.sense[kind]
        modes = (self.cfg.access_av, self.cfg.access_connected, self.cfg.access_rsu)
        if engine.serves(channel, self.kernel, modes):  # the same results, compiled (desim.net.engine)
            served = engine.ChannelEngine(
                self.kernel, self.medium, kind, rng, sense=sense, queue_limit=cfg.queue_limit, tap=tap,
                contention=cfg.contention, seq=self._seq,
            )  # fmt: skip
            self.kernel.engines.append(served)
            return served
        mac = EdcaMac(
            self.kernel,
            self.medium,
            kind,
            rng,
            sense=sense,
            queue_limit=cfg.queue_limit,
            tap=tap,
            contention=cfg.contention,
        )
        sense.listener = mac
        return mac

    def add_class(self, cls: str, *, channel: str, psid: int, ac: str) -> None:
        """Carry an application's message class on `channel` ("cch", "sch") with its PSID and access
        category (desim.apps)."""
        self.class_channel[cls], self.psid[cls], self.ac[cls] = channel, psid, ac

    def put(self, item: DsrcSend) -> None:
        message = item.message
        n_bytes = self.mpdu_bytes(message.cls, len(message.payload))
        kind = self.class_channel[message.cls]
        self.macs[kind].enqueue(
            Frame(message, item.device, kind, self.ac[message.cls], n_bytes, self.kernel.now)
        )

    def mpdu_bytes(self, cls: str, payload_bytes: int) -> int:
        """The MPDU of a payload of the class (security, WSMP, LLC: messages.frame_bytes), memoised."""
        n_bytes = self._mpdu_bytes.get((cls, payload_bytes))
        if n_bytes is None:
            n_bytes = self._mpdu_bytes[(cls, payload_bytes)] = int(
                messages.frame_bytes(
                    payload_bytes,
                    security=self.cfg.security,
                    certificate_bytes=self.cfg.certificate_bytes,
                    psid=self.psid[cls],
                )
            )
        return n_bytes

    @property
    def engines(self) -> list[engine.ChannelEngine]:
        """The channels served by a channel engine (desim.net.engine)."""
        return [mac for mac in self.macs.values() if isinstance(mac, engine.ChannelEngine)]

    @property
    def links_evaluated(self) -> int:
        """Candidate links evaluated over the run (the medium's and the channel engines')."""
        return self.medium.links_evaluated + sum(mac.links_evaluated for mac in self.engines)

    def cbr_cch_mean(self) -> float | None:
        """Control-channel busy ratio (time a device senses a frame above CCA, or sends), over devices."""
        if not self.devices.n:
            return None
        presence_s = self.devices.presence_s(self.kernel.now)
        cch = self.channels["cch"]
        cch.ensure_devices(self.devices.n)
        seen = presence_s > 0
        return float(np.mean(cch.busy_s[seen] / presence_s[seen])) if seen.any() else None
