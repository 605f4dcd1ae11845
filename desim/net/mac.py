"""IEEE 802.11p EDCA broadcast access for every device on one channel (one queue per device).

Each device serves its queue in access-category order, FIFO within a category. A frame
waits AIFS[AC] + a backoff of uniform [0, CWmin[AC]] slots after the device is free (broadcast:
no ACK, no retry, CW stays at CWmin). IEEE 1609.4 alternating devices start only where the
frame fits inside their channel's interval after the guard. If the medium is sensed busy at
the access instant, the frame is deferred to the end of the sensed frames plus a new
AIFS + backoff (a simplification of slot-by-slot freezing). A full queue drops the frame.
A frame's end is a MAC event only if another frame is queued by then (one access event per frame
otherwise). Backoffs are drawn from the MAC's stream in blocks of BACKOFF_BLOCK.
"""

from collections import defaultdict

import numpy as np

from desim.kernel.env import Kernel, Priority
from desim.net.batches import Transmitted
from desim.net.devices import ALTERNATING
from desim.net.frames import Frame
from radio_models import airtime_s, wave1609
from radio_models.mac80211p import SLOT_S, aifs_s, draw_backoff_slots

AC_ORDER = {"AC_VO": 0, "AC_VI": 1, "AC_BE": 2, "AC_BK": 3}
AIFS_S = {ac: aifs_s(ac) for ac in AC_ORDER}
BACKOFF_BLOCK = 256
"""Backoffs are drawn this many at a time per access category (one rng call instead of 256)."""


def queue_drop(frame: Frame, channel_number: int, t_s: float) -> Transmitted:
    """The record of a frame dropped at a full queue (outcome queue_drop)."""
    message = frame.message
    return Transmitted(
        message, "dsrc", channel_number, t_s, len(message.payload), frame.mpdu_bytes, outcome="queue_drop"
    )


class Airtimes:
    """Airtime of an MPDU at one rate, memoised by size (a run has few sizes)."""

    def __init__(self, rate_mbps: float):
        self.rate_mbps = rate_mbps
        self._s: dict[int, float] = {}

    def of(self, mpdu_bytes: int) -> float:
        duration = self._s.get(mpdu_bytes)
        if duration is None:
            duration = self._s[mpdu_bytes] = float(airtime_s(mpdu_bytes, self.rate_mbps))
        return duration


class ChannelMac:
    """The MAC of every device on one channel; frames go to `medium.start` when they win access."""

    def __init__(
        self, kernel: Kernel, medium, channel_kind: str, rng: np.random.Generator, *, queue_limit: int, tap
    ):
        """`tap` takes the Transmitted record of a frame dropped at a full queue (outcome queue_drop)."""
        self.kernel, self.medium, self.kind, self.rng = kernel, medium, channel_kind, rng
        self.airtimes = Airtimes(medium.channels[channel_kind].cfg.rate_mbps)
        self.channel_number = medium.channels[channel_kind].cfg.number
        self.queue_limit, self.tap = queue_limit, tap
        self.queues: dict[int, list[Frame]] = defaultdict(list)
        self.busy: set[int] = set()
        """Devices with a MAC event pending (an access, or the end of their own frame with more queued)."""
        self.sending_until_s: dict[int, float] = {}
        """End of each device's last frame: one sent with nothing queued behind it has no end event;
        a frame queued before that end waits for it, as if there had been one."""
        self._backoffs: dict[str, list[int]] = {}

    def enqueue(self, frame: Frame) -> None:
        """Queue a frame; it is dropped (and reported) if the device's queue is full."""
        device = frame.device
        queue = self.queues[device]
        if len(queue) >= self.queue_limit:
            self.tap.put(queue_drop(frame, self.channel_number, self.kernel.now))
            return
        queue.append(frame)
        if len(queue) > 1:
            queue.sort(key=lambda f: AC_ORDER[f.ac])
        if device not in self.busy:
            end_s = self.sending_until_s.get(device, -1.0)
            if end_s > self.kernel.now:  # its own frame is still on the air
                self._contend_after(device, end_s)
            else:
                self._contend(device, self.kernel.now)

    def duration_s(self, frame: Frame) -> float:
        """Airtime of the frame at this channel's rate (memoised by size)."""
        return self.airtimes.of(frame.mpdu_bytes)

    def _backoff_slots(self, ac: str) -> int:
        """Next broadcast backoff of the category: uniform in [0, CWmin] slots, drawn in blocks."""
        pool = self._backoffs.get(ac)
        if not pool:
            block = draw_backoff_slots(ac, self.rng, BACKOFF_BLOCK)
            pool = self._backoffs[ac] = block.tolist()[::-1]
        return pool.pop()

    def _contend_after(self, device: int, end_s: float) -> None:
        """Contend again when the device's frame on the air ends."""
        self.busy.add(device)
        self.kernel.at(end_s, Priority.SEND, "mac.free").callbacks.append(
            lambda _e: self._contend(device, end_s)
        )

    def _contend(self, device: int, ready_s: float) -> None:
        queue = self.queues[device]
        if not queue or not self.medium.devices.present[device]:
            queue.clear()
            self.busy.discard(device)
            return
        self.busy.add(device)
        ac = queue[0].ac
        t_s = ready_s + AIFS_S[ac] + self._backoff_slots(ac) * SLOT_S
        if self.medium.devices.access[device] == ALTERNATING:
            t_s = float(wave1609.next_start_s(t_s, self.duration_s(queue[0]), self.kind, "alternating"))
        self.kernel.at(t_s, Priority.SEND, "mac.access").callbacks.append(lambda _e: self._access(device))

    def _access(self, device: int) -> None:
        queue = self.queues[device]
        if not queue or not self.medium.devices.present[device]:
            queue.clear()
            self.busy.discard(device)
            return
        now = self.kernel.now
        busy_until_s = self.medium.sensed_busy_until_s(device, self.kind)
        if busy_until_s > now:
            self._contend(device, busy_until_s)
            return
        frame = queue.pop(0)
        duration = self.duration_s(frame)
        self.medium.start(frame, duration)
        end_s = now + duration
        self.sending_until_s[device] = end_s
        if queue:
            self._contend_after(device, end_s)
        else:
            self.busy.discard(device)
