"""Clear channel assessment: what every device senses on each DSRC channel, and when that changes.

A device senses its channel busy while it transmits, while a frame whose own power at it reaches the
preamble-detect threshold is on the air, or while the sum of the powers of every frame on the air at
it reaches the energy-detect threshold [IEEE 802.11-2016 17.3.10.6]. The medium calls `on_start(tx)`
and `on_end(tx, failed)`; the listener of the channel (its MAC) hears `on_busy(devices, t_s)` and
`on_idle(devices, t_s)` with the devices whose sensed state changed. The work per frame is one compiled
pass over the frame's candidate receivers and its sender (desim.net.cca_core), never over all devices.

A device whose last locked reception failed (error-rate reception) counts its AIFS from EIFS_EXTRA_US
after that reception's end, until it decodes a frame again (`aifs_from_s`) [IEEE 802.11-2016
10.3.2.3.7].
"""

import numpy as np

from desim.net import cca_core
from desim.net.frames import DELIVERED
from radio_models.mac80211p import EIFS_EXTRA_US
from radio_models.phy80211p import dbm_to_mw

NOBODY = np.zeros(0, bool)
TRACKED_SHARE = 1e-3
"""A frame is tracked at the devices where its power reaches this share of the lower threshold: weaker
ones add < 0.1 % of it each, and a handful overlap at a time, so the sums move by < 0.05 dB (design
choice: it keeps the work per frame to the devices it can affect)."""


class SenseListener:
    """What a channel's CCA tells (its MAC): the devices whose sensed state just changed, of those it
    watches (`watching`: bool per device index, beyond its length not watched; None: every device)."""

    watching: np.ndarray | None = None

    def on_busy(self, devices: np.ndarray, t_s: float) -> None:
        """`devices` [k] int: device indices that went idle -> busy at t_s [s]."""

    def on_idle(self, devices: np.ndarray, t_s: float) -> None:
        """`devices` [k] int: device indices that went busy -> idle at t_s [s]."""


class ChannelSense:
    """Per-device CCA state of one channel (arrays over device indices, grown on demand)."""

    def __init__(self, *, preamble_dbm: float, energy_dbm: float):
        self.preamble_mw, self.energy_mw = float(dbm_to_mw(preamble_dbm)), float(dbm_to_mw(energy_dbm))
        self.track_mw = min(self.preamble_mw, self.energy_mw) * TRACKED_SHARE
        self.listener: SenseListener = SenseListener()
        self.power_mw = np.zeros(0)
        """[n] float, mW: sum of the powers of the frames on the air at each device."""
        self.on_air = np.zeros(0, np.int32)
        """[n] int: frames on the air that reach each device (its power sum is reset to 0 at none)."""
        self.detected = np.zeros(0, np.int32)
        """[n] int: frames on the air at or above the preamble-detect threshold at each device."""
        self.sending = np.zeros(0, np.int32)
        """[n] int: the device's own frames on the air."""
        self.busy = np.zeros(0, bool)
        self.idle_since_s = np.zeros(0)
        """[n] float, s: start of each device's latest idle period (kept while busy)."""
        self.busy_since_s = np.zeros(0)
        """[n] float, s: start of each device's latest busy period."""
        self.eifs_until_s = np.zeros(0)
        """[n] float, s: after a failed reception, its end + EIFS_EXTRA_US (AIFS counts from there)."""

    def ensure(self, n: int) -> None:
        """Grow the arrays to n devices (new devices sense idle since t = 0)."""
        pad = n - len(self.busy)
        if pad > 0:
            grow = lambda a: np.concatenate((a, np.zeros(pad, a.dtype)))  # noqa: E731
            self.power_mw, self.on_air, self.detected = map(grow, (self.power_mw, self.on_air, self.detected))
            self.sending, self.busy = grow(self.sending), grow(self.busy)
            self.idle_since_s, self.busy_since_s = grow(self.idle_since_s), grow(self.busy_since_s)
            self.eifs_until_s = grow(self.eifs_until_s)

    def sensed_idle_since_s(self, device: int, t_s: float, vulnerable_s: float) -> float | None:
        """Start of the idle period the device senses at t_s, or None if busy. A busy period that
        began less than `vulnerable_s` before t_s is not sensed yet (CCA and turnaround time), unless
        the device is sending itself."""
        if device >= len(self.busy) or not self.busy[device]:
            return float(self.idle_since_s[device]) if device < len(self.busy) else 0.0
        if not self.sending[device] and t_s - self.busy_since_s[device] < vulnerable_s:
            return float(self.idle_since_s[device])
        return None

    def aifs_from_s(self, device: int, idle_s: float) -> float:
        """The instant a device's AIFS counts from, for an idle period that began at idle_s (EIFS)."""
        return max(idle_s, float(self.eifs_until_s[device])) if device < len(self.eifs_until_s) else idle_s

    def received(self, candidates: np.ndarray, locked: np.ndarray, outcome: np.ndarray, t_s: float) -> None:
        """A frame's locked receptions (`locked` per candidate) ended at t_s: those that decoded it clear
        their EIFS, the others start one."""
        cca_core.received(
            self.eifs_until_s, candidates, locked, outcome, DELIVERED, t_s + EIFS_EXTRA_US / 1e6
        )

    def change(self, tx, sign: int, t_s: float) -> None:
        """Add (sign 1, at its start) or remove (sign -1, at its end) a frame, then report changes. The
        state of the frame's tracked candidates is updated in one compiled pass (desim.net.cca_core)."""
        sender = tx.frame.device
        if len(tx.power_mw) > len(self.busy) or sender >= len(self.busy):
            self.ensure(max(len(tx.power_mw), sender + 1))
        watching = self.listener.watching
        watch = (NOBODY, True) if watching is None else (watching, False)
        if sign > 0:
            changed = cca_core.add_frame(
                self.power_mw, self.on_air, self.detected, self.sending, self.busy, self.busy_since_s,
                tx.candidates, tx.power_mw, sender, self.track_mw, self.preamble_mw, self.energy_mw, t_s,
                *watch,
            )  # fmt: skip
            if len(changed):
                self.listener.on_busy(changed, t_s)
        else:
            changed = cca_core.remove_frame(
                self.power_mw, self.on_air, self.detected, self.sending, self.busy, self.idle_since_s,
                tx.candidates, tx.power_mw, sender, self.track_mw, self.preamble_mw, self.energy_mw, t_s,
                *watch,
            )  # fmt: skip
            if len(changed):
                self.listener.on_idle(changed, t_s)


class Cca:
    """The CCA of both channels, hooked into the medium at each frame's start and end."""

    def __init__(self, sense: dict[str, ChannelSense], *, now):
        """`sense`: channel kind -> its ChannelSense; `now()`: the kernel's current time [s]."""
        self.sense, self.now = sense, now

    @classmethod
    def of_channels(cls, channels: dict, *, now) -> "Cca":
        """A CCA for each channel from its section's thresholds (cca_threshold_dbm, cca_ed_threshold_dbm)."""
        sense = {
            kind: ChannelSense(preamble_dbm=ch.cfg.cca_threshold_dbm, energy_dbm=ch.cfg.cca_ed_threshold_dbm)
            for kind, ch in channels.items()
        }
        return cls(sense, now=now)

    def on_start(self, tx) -> None:
        """A frame (desim.net.medium.Transmission) went on the air now."""
        self.sense[tx.channel.kind].change(tx, 1, self.now())

    def on_end(self, tx, outcome: np.ndarray) -> None:
        """A frame left the air now; `outcome` per candidate (error-rate reception: its locked receivers
        that did not decode it use EIFS)."""
        sense = self.sense[tx.channel.kind]
        if tx.locked is not None:
            sense.ensure(len(tx.power_mw))
            sense.received(tx.candidates, tx.locked, outcome, self.now())
        sense.change(tx, -1, self.now())


class NoCca:
    """No CCA state kept (the legacy MAC senses through Medium.sensed_busy_until_s)."""

    def on_start(self, tx) -> None:
        pass

    def on_end(self, tx, outcome: np.ndarray) -> None:
        pass
