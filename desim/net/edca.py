"""Slotted IEEE 802.11 EDCA broadcast access for every device on one channel [IEEE 802.11-2016 10.22.2].

Each device has one EDCA function per access category (a FIFO queue and a backoff); the queue limit
counts the frames of all of them. With `contention="dcf"` a device has one function for all frames
(AIFSN 2, CWmin 15: ns-3.37 OcbWifiMac without QoS). Times are whole microseconds, as the kernel's.

- Immediate access: a frame that finds its function's queue empty, no backoff pending and the medium
  sensed idle for at least AIFS is sent at once [10.22.2.3].
- Otherwise a counter uniform in [0, CWmin] is drawn (broadcast: no ACK, CW stays at CWmin). Slot
  boundaries lie at AIFS after the medium became idle as the device senses it (desim.net.cca) and
  each slot after; at each boundary the counter is decremented, or the frame sent if it is 0
  [10.22.2.4]. An uninterrupted countdown sends at idle + AIFS + counter slots; a busy medium
  freezes the counter until it is idle again and a new AIFS has passed. DCF decrements at the end of
  each idle slot only, not at the AIFS boundary (ns-3.37 ChannelAccessManager::UpdateBackoff counts
  that boundary for QoS only).
- Post-transmission backoff: a new counter after each own frame, counted down even with an empty queue.
- EIFS: after a reception it failed to decode, a device waits EIFS - DIFS more before its AIFS
  (desim.net.cca `aifs_from_s`) [10.3.2.3.7].
- A frame that started less than VULNERABLE_US before a device decides is not sensed by it: stations
  whose counters reach 0 in the same slot transmit together (same-slot collisions).
- Internal collision: functions of one device reaching 0 in the same slot: the highest category
  sends, the others draw a new counter (broadcast: CW stays at CWmin) [10.22.2.4].
- IEEE 1609.4 alternating devices send only where the frame fits in their channel's interval after
  the guard; a countdown that would end elsewhere keeps the decrements made before its interval ended
  and continues, after a new AIFS, in the channel's next interval.

Each countdown is one kernel event at its computed expiry; a busy transition cancels it (the event
finds its generation outdated) and the next idle transition schedules the new expiry. Where its compiled
parts cover a channel, desim.net.engine runs this MAC (and the medium) in compiled code instead, with the
same results.
"""

from dataclasses import dataclass, field

import numpy as np

from desim.kernel.env import Kernel, Priority
from desim.net.cca import ChannelSense, SenseListener
from desim.net.devices import ALTERNATING
from desim.net.frames import Frame
from desim.net.mac import Airtimes, queue_drop
from radio_models import wave1609
from radio_models.mac80211p import DCF, EDCA, SIFS_US, SLOT_US, VULNERABLE_US, Edca

BACKOFF_BLOCK = 256
"""Backoffs are drawn this many at a time per parameter set (one rng call instead of 256)."""
CONTENTIONS = ("edca", "dcf")
OWN_FRAME_LAG_US = 1
"""A device knows at once that it sends: its other functions freeze from the next microsecond."""


def functions(contention: str) -> dict[str, Edca]:
    """A device's EDCA functions by key, highest priority first: one per access category, or one "DCF"
    for all (`contention`, one of CONTENTIONS)."""
    if contention not in CONTENTIONS:
        raise ValueError(f"contention={contention!r} is not allowed; allowed: {', '.join(CONTENTIONS)}")
    return {"DCF": DCF} if contention == "dcf" else EDCA


def aifs_us(params: Edca) -> int:
    """AIFS = SIFS + AIFSN x slot [IEEE 802.11-2016 10.22.2.2]."""
    return SIFS_US + params.aifsn * SLOT_US


def _us(t_s: float) -> int:
    return round(t_s * 1e6)


@dataclass(slots=True)
class Backoff:
    """One EDCA function of one device: its queue and backoff state [IEEE 802.11-2016 10.22.2]."""

    device: int
    key: str
    """Access category, or "DCF"."""
    aifs_us: int
    """AIFS = SIFS + AIFSN x slot [10.22.2.2]."""
    first_boundary: int
    """Index of the first slot boundary after AIFS that decrements (0: EDCA; 1: DCF)."""
    queue: list[Frame] = field(default_factory=list)
    counter: int | None = None
    """Backoff slots left; None: no backoff pending."""
    ref_us: int | None = None
    """While counting down: the sensed-idle instant its AIFS runs from; None: frozen or away."""
    away: bool = False
    """1609.4: waiting for its channel's next interval."""
    generation: int = 0
    """Incremented to cancel the pending expiry event."""

    @property
    def counting(self) -> bool:
        return self.ref_us is not None and not self.away

    def expiry_us(self) -> int:
        return self.ref_us + self.aifs_us + self.counter * SLOT_US

    def decrements_before(self, until_us: int) -> int:
        """Decrements made at the slot boundaries before until_us (at most the counter)."""
        t0_us = self.ref_us + self.aifs_us
        passed = 0 if until_us <= t0_us else (until_us - t0_us - 1) // SLOT_US + 1
        return min(max(passed - self.first_boundary, 0), self.counter)


class EdcaMac(SenseListener):
    """The MAC of every device on one channel: frames go to `medium.start` when they win access; the
    channel's CCA (`sense`) reports each device's busy/idle transitions to `on_busy` / `on_idle`."""

    def __init__(self, kernel: Kernel, medium, channel_kind: str, rng, *, sense: ChannelSense, **kw):
        """`rng`: numpy Generator of the backoffs. Keywords: `queue_limit` (frames per device), `tap`
        (takes the Transmitted record of a frame dropped at a full queue), `contention` (CONTENTIONS)."""
        self.kernel, self.medium, self.kind, self.rng, self.sense = kernel, medium, channel_kind, rng, sense
        self.queue_limit, self.tap = kw["queue_limit"], kw["tap"]
        self.params = functions(kw.get("contention", "edca"))
        self.channel_number = medium.channels[channel_kind].cfg.number
        self.airtimes = Airtimes(medium.channels[channel_kind].cfg.rate_mbps)
        self.functions: dict[int, dict[str, Backoff]] = {}
        """device -> its functions by key, highest priority first."""
        self.watching = np.zeros(0, bool)
        """[n] bool: devices with a backoff pending, the only ones the CCA tells of transitions."""
        self._backoffs: dict[str, list[int]] = {}

    def duration_s(self, frame: Frame) -> float:
        """Airtime of the frame at this channel's rate."""
        return self.airtimes.of(frame.mpdu_bytes)

    def _functions(self, device: int) -> dict[str, Backoff]:
        fns = self.functions.get(device)
        if fns is None:
            self._forget_departed()
            first = 1 if "DCF" in self.params else 0
            fns = self.functions[device] = {
                key: Backoff(device, key, aifs_us(p), first) for key, p in self.params.items()
            }
            if device >= len(self.watching):
                self.watching = np.concatenate(
                    (self.watching, np.zeros(device + 1 - len(self.watching), bool))
                )
            self.sense.ensure(device + 1)
        return fns

    def _forget_departed(self) -> None:
        """Drop the functions of devices that left with nothing pending (no event refers to them, and they
        never send again), so that the MAC's state is bounded by the devices present, not the run's."""
        present = self.medium.devices.present
        gone = [
            d
            for d, fns in self.functions.items()
            if not present[d] and all(f.counter is None and not f.queue for f in fns.values())
        ]
        for device in gone:
            del self.functions[device]

    def enqueue(self, frame: Frame) -> None:
        """Queue a frame (dropped and reported if the device's queue is full); send it at once if its
        function has no backoff pending and the device has sensed the medium idle for AIFS."""
        device, now = frame.device, self.kernel.now
        fns = self._functions(device)
        if sum(len(b.queue) for b in fns.values()) >= self.queue_limit:
            self.tap.put(queue_drop(frame, self.channel_number, now))
            return
        b = fns["DCF"] if "DCF" in fns else fns[frame.ac]
        b.queue.append(frame)
        if b.counter is not None:  # a countdown is under way (the queue was not empty, or post-backoff)
            return
        idle_s = self.sense.sensed_idle_since_s(device, now, VULNERABLE_US / 1e6)
        idle_for_us = -1 if idle_s is None else _us(now) - _us(self.sense.aifs_from_s(device, idle_s))
        if idle_for_us >= b.aifs_us and self._fits(device, now, frame):
            self._send(b)
            return
        self._draw(b)
        self._count_sensed(b, _us(now) - b.aifs_us)

    def on_busy(self, devices: np.ndarray, t_s: float) -> None:
        for device in devices.tolist():
            for b in self.functions[device].values():
                if b.counter is not None and b.counting:
                    self._freeze(b, _us(t_s), VULNERABLE_US)

    def on_idle(self, devices: np.ndarray, t_s: float) -> None:
        for device in devices.tolist():
            for b in self.functions[device].values():
                if b.counter is not None and b.ref_us is None and not b.away:
                    self._count_from(b, _us(self.sense.aifs_from_s(device, t_s)))

    def _draw(self, b: Backoff) -> None:
        """A new backoff counter, uniform in [0, CWmin] (broadcast), frozen until counted from an idle."""
        pool = self._backoffs.get(b.key)
        if not pool:
            block = self.rng.integers(0, self.params[b.key].cw_min, BACKOFF_BLOCK, endpoint=True)
            pool = self._backoffs[b.key] = block.tolist()[::-1]
        b.counter, b.ref_us = pool.pop(), None
        b.generation += 1
        self.watching[b.device] = True

    def _count_sensed(self, b: Backoff, floor_us: int) -> None:
        """Count down from the idle period the device senses now (not before floor_us), or stay frozen."""
        sense, now = self.sense, self.kernel.now
        idle_s = sense.sensed_idle_since_s(b.device, now, VULNERABLE_US / 1e6)
        if idle_s is None:
            return
        self._count_from(b, max(_us(sense.aifs_from_s(b.device, idle_s)), floor_us))
        if sense.busy[b.device] and b.counting:  # a frame it cannot sense yet
            self._freeze(b, _us(float(sense.busy_since_s[b.device])), VULNERABLE_US)

    def _count_from(self, b: Backoff, ref_us: int) -> None:
        """Start (or resume) the countdown with AIFS from ref_us; one event at its expiry."""
        b.ref_us = ref_us
        b.generation += 1
        t_s = b.expiry_us() / 1e6
        if not self._fits(b.device, t_s, b.queue[0] if b.queue else None):
            self._suspend(b)
            return
        generation = b.generation
        self.kernel.at(t_s, Priority.SEND, "edca.access").callbacks.append(
            lambda _e: self._expire(b, generation)
        )

    def _freeze(self, b: Backoff, t_us: int, lag_us: int) -> None:
        """The medium went busy at t_us, sensed lag_us later: keep the decrements made before that."""
        if b.expiry_us() < t_us + lag_us:
            return  # it decides to send before it senses the frame: same-slot collision
        b.counter -= b.decrements_before(t_us + lag_us)
        b.ref_us = None
        b.generation += 1

    def _fits(self, device: int, t_s: float, frame: Frame | None) -> bool:
        """Whether a frame started at t_s fits the device's 1609.4 channel interval (continuous: always)."""
        if self.medium.devices.access[device] != ALTERNATING:
            return True
        duration_s = self.duration_s(frame) if frame is not None else 0.0
        return float(wave1609.next_start_s(t_s, duration_s, self.kind, "alternating")) == t_s

    def _suspend(self, b: Backoff) -> None:
        """1609.4: the countdown would not end inside the channel's interval; keep the decrements made
        before the interval ends and continue in the next interval of the channel."""
        ref_s = b.ref_us / 1e6
        back_s = float(wave1609.next_start_s(ref_s, 0.0, self.kind, "alternating"))
        if back_s == ref_s:  # counting inside its interval: the boundaries before it ends count
            leave_s = float(wave1609.interval_end_s(ref_s, self.kind))
            b.counter -= b.decrements_before(_us(leave_s))
            back_s = float(wave1609.next_start_s(leave_s, 0.0, self.kind, "alternating"))
        self._away_until(b, back_s)

    def _away_until(self, b: Backoff, back_s: float) -> None:
        b.ref_us, b.away = None, True
        b.generation += 1
        generation = b.generation
        self.kernel.at(back_s, Priority.SEND, "edca.back").callbacks.append(
            lambda _e: self._back(b, generation)
        )

    def _back(self, b: Backoff, generation: int) -> None:
        """Back on its channel: a new AIFS from now (or from the end of a busy period it senses)."""
        if generation == b.generation:
            b.away = False
            self._count_sensed(b, _us(self.kernel.now))

    def _expire(self, b: Backoff, generation: int) -> None:
        """A counter reached 0: of the device's functions due now, the highest with a frame that fits
        sends (none if the device sent in this slot already); the other due ones with frames draw
        again (internal collision), the empty ones end."""
        if generation != b.generation:
            return
        device, now, now_us = b.device, self.kernel.now, _us(self.kernel.now)
        fns = self.functions[device]
        if not self.medium.devices.present[device]:
            for f in fns.values():
                f.queue.clear()
        due = [f for f in fns.values() if f.counter is not None and f.counting and f.expiry_us() == now_us]
        winner, sending = None, bool(self.sense.sending[device])  # it sent in this slot already
        for f in due:
            f.counter, f.ref_us = None, None
            f.generation += 1
            if not f.queue:
                continue
            if not self._fits(device, now, f.queue[0]):  # a frame queued during its post-backoff
                f.counter = 0
                duration_s = self.duration_s(f.queue[0])
                self._away_until(f, float(wave1609.next_start_s(now, duration_s, self.kind, "alternating")))
            elif winner is None and not sending:
                winner = f
            else:
                self._draw(f)
        self.watching[device] = any(f.counter is not None for f in fns.values())
        if winner is not None:
            self._send(winner)

    def _send(self, b: Backoff) -> None:
        """Put the function's head frame on the air now and draw its post-transmission backoff (counted
        from the next idle); the device's other countdowns freeze."""
        frame = b.queue.pop(0)
        now = self.kernel.now
        self._draw(b)
        for f in self.functions[b.device].values():
            if f is not b and f.counter is not None and f.counting:
                self._freeze(f, _us(now), OWN_FRAME_LAG_US)
        self.medium.start(frame, self.duration_s(frame))
