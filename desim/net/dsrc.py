"""The DSRC path: a message becomes a frame of its class's channel (WAVE layer sizes), waits in its
device's EDCA queue (desim.net.mac) and goes on the shared medium (desim.net.medium), which hands the
ended frame to the DSRC reception element."""

import numpy as np

from desim import messages
from desim.config import RadioSection
from desim.net.batches import DsrcSend
from desim.net.devices import DeviceTable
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
        self._mpdu_bytes: dict[tuple[str, int], int] = {}
        """(class, payload bytes) -> MPDU bytes: a run has few sizes."""
        self.medium = Medium(kernel, devices, channels, out)
        self.macs = {
            kind: ChannelMac(
                kernel,
                self.medium,
                kind,
                rngs.stream(f"radio.mac.{kind}"),
                queue_limit=ch.cfg.queue_limit,
                tap=tap,
            )
            for kind, ch in channels.items()
        }

    def put(self, item: DsrcSend) -> None:
        message = item.message
        n_bytes = self._mpdu_bytes.get((message.cls, len(message.payload)))
        if n_bytes is None:
            n_bytes = self._mpdu_bytes[(message.cls, len(message.payload))] = int(
                messages.frame_bytes(
                    len(message.payload),
                    security=self.cfg.security,
                    certificate_bytes=self.cfg.certificate_bytes,
                    psid=PSID[message.cls],
                )
            )
        kind = CLASS_CHANNEL[message.cls]
        self.macs[kind].enqueue(
            Frame(message, item.device, kind, self.ac[message.cls], n_bytes, self.kernel.now)
        )

    def cbr_cch_mean(self) -> float | None:
        """Control-channel busy ratio (time a device senses a frame above CCA, or sends), over devices."""
        if not self.devices.n:
            return None
        presence_s = self.devices.presence_s(self.kernel.now)
        cch = self.channels["cch"]
        cch.ensure_devices(self.devices.n)
        seen = presence_s > 0
        return float(np.mean(cch.busy_s[seen] / presence_s[seen])) if seen.any() else None
