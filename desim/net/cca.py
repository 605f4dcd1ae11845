"""Clear channel assessment: what every device senses on each DSRC channel, and when that changes.

A device senses its channel busy while it transmits, while a frame whose own power at it reaches the
preamble-detect threshold is on the air, or while the sum of the powers of every frame on the air at
it reaches the energy-detect threshold [IEEE 802.11-2016 17.3.10.6]. The medium updates the state at
each frame's start and end (one compiled pass over the frame's candidate receivers and its sender,
desim.net.cca_core, never over all devices); the listener of the channel (its MAC) hears
`on_busy(devices, t_s)` and `on_idle(devices, t_s)` with the devices whose sensed state changed.

A device whose last locked reception failed (error-rate reception) counts its AIFS from EIFS_EXTRA_US
after that reception's end, until it decodes a frame again (`aifs_from_s`) [IEEE 802.11-2016
10.3.2.3.7].
"""

import numpy as np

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
    """Per-device CCA state of one channel (arrays over device indices, grown on demand). The float and
    int states are the rows of two arrays (`f`, `i`), the form the medium's compiled passes take them in
    (desim.net.air_core: a frame's start adds it, its end removes it and reports the changes)."""

    def __init__(self, *, preamble_dbm: float, energy_dbm: float):
        self.preamble_mw, self.energy_mw = float(dbm_to_mw(preamble_dbm)), float(dbm_to_mw(energy_dbm))
        self.track_mw = min(self.preamble_mw, self.energy_mw) * TRACKED_SHARE
        self.listener: SenseListener = SenseListener()
        self._set(np.zeros((4, 0)), np.zeros((3, 0), np.int32), np.zeros(0, bool))

    def _set(self, f: np.ndarray, i: np.ndarray, busy: np.ndarray) -> None:
        self.f, self.i, self.busy = f, i, busy
        self.power_mw, self.idle_since_s, self.busy_since_s, self.eifs_until_s = f
        """[n] mW: sum of the powers of the frames on the air at each device; [n] s: start of each
        device's latest idle period (kept while busy), of its latest busy period, and after a failed
        reception its end + EIFS_EXTRA_US (AIFS counts from there)."""
        self.on_air, self.detected, self.sending = i
        """[n] int: frames on the air that reach each device (its power sum is reset to 0 at none), those
        at or above the preamble-detect threshold, the device's own frames on the air."""

    def ensure(self, n: int) -> None:
        """Grow the arrays to n devices (new devices sense idle since t = 0)."""
        pad = n - len(self.busy)
        if pad > 0:
            grow = lambda a: np.concatenate((a, np.zeros((*a.shape[:-1], pad), a.dtype)), axis=-1)  # noqa: E731
            self._set(grow(self.f), grow(self.i), grow(self.busy))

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

    def watch(self) -> tuple[np.ndarray, bool]:
        """(watching, watch_all) as the compiled passes take the listener's `watching`."""
        watching = self.listener.watching
        return (NOBODY, True) if watching is None else (watching, False)


class Cca:
    """The CCA of both channels (channel kind -> its ChannelSense), updated by the medium at each frame's
    start and end."""

    def __init__(self, sense: dict[str, ChannelSense]):
        self.sense = sense

    @classmethod
    def of_channels(cls, channels: dict) -> "Cca":
        """A CCA for each channel from its section's thresholds (cca_threshold_dbm, cca_ed_threshold_dbm)."""
        return cls(
            {
                kind: ChannelSense(
                    preamble_dbm=ch.cfg.cca_threshold_dbm, energy_dbm=ch.cfg.cca_ed_threshold_dbm
                )
                for kind, ch in channels.items()
            }
        )
