"""The frames on the air of one DSRC channel, as arrays: what a frame's start, end and decoding read of
the frames it may overlap, without a Python object per frame.

A frame takes a slot at its start and keeps it while it may still overlap a frame on the air (until a
frame starts more than the longest duration so far after its end, as ns-3's InterferenceHelper keeps
events). Per slot: start and end times, sender and tx_id, its candidates, its power at every device
(dense, 0 where it is not a candidate) and its per-candidate reception flags (detectable, locked, busy:
desim.net.error_reception). `order` lists the live slots in start order, the order powers are summed in.
The compiled passes over them are desim.net.air_core's.
"""

import numpy as np

FIRST_SLOTS = 16
"""Slots at first; doubled when every one is live."""


class Air:
    """The live frames of one channel (module docstring); arrays grow with the devices and the slots."""

    def __init__(self, n_devices: int = 0):
        self.times = np.zeros((0, 2))
        """[slots, 2] s: start and end of each slot's frame."""
        self.ids = np.zeros((0, 3), np.int64)
        """[slots, 3]: sender device, tx_id and number of candidates of each slot's frame."""
        self.cand = np.zeros((0, 0), np.int64)
        """[slots, devices]: the frame's candidate device indices (the first ids[:, 2])."""
        self.power_mw = np.zeros((0, 0))
        """[slots, devices] mW: the frame's power at every device, 0 where it is not a candidate."""
        self.flags = np.zeros((0, 3, 0), bool)
        """[slots, 3, devices]: per candidate (position), detectable, locked, busy (error-rate reception)."""
        self.links = np.zeros((0, 4, 0))
        """[slots, 4, devices]: per candidate, distance (m), mean and faded power (dBm), lowest SINR (dB):
        what the channel engine (desim.net.engine) keeps of a frame until its end is passed on."""
        self.outcome = np.zeros((0, 0), np.int8)
        """[slots, devices]: per candidate, the outcome code at the frame's end (the engine's)."""
        self.order = np.zeros(0, np.int64)
        """[slots]: the live slots in start order (the first meta[0])."""
        self.free = np.zeros(0, np.int64)
        """[slots]: the free slots (the first meta[1])."""
        self.meta = np.zeros(2, np.int64)
        """[live slots, free slots]."""
        self._grow(FIRST_SLOTS, n_devices)

    @property
    def width(self) -> int:
        """Devices each slot has room for."""
        return self.power_mw.shape[1]

    def ensure(self, n_devices: int) -> None:
        """Room for n_devices in every slot (new devices: no power, as they were not there)."""
        if n_devices > self.width:
            self._grow(len(self.order), max(n_devices, 2 * self.width))

    def more_slots(self) -> None:
        """Double the slots (all were live)."""
        self._grow(2 * len(self.order), self.width)

    def _grow(self, slots: int, width: int) -> None:
        old_slots, old_width = len(self.order), self.width
        times, ids = np.zeros((slots, 2)), np.zeros((slots, 3), np.int64)
        cand, power_mw = np.zeros((slots, width), np.int64), np.zeros((slots, width))
        flags, links = np.zeros((slots, 3, width), bool), np.zeros((slots, 4, width))
        outcome = np.zeros((slots, width), np.int8)
        times[:old_slots], ids[:old_slots] = self.times, self.ids
        cand[:old_slots, :old_width], power_mw[:old_slots, :old_width] = self.cand, self.power_mw
        flags[:old_slots, :, :old_width], links[:old_slots, :, :old_width] = self.flags, self.links
        outcome[:old_slots, :old_width] = self.outcome
        order, free = np.zeros(slots, np.int64), np.zeros(slots, np.int64)
        live, n_free = self.meta
        order[:live] = self.order[:live]
        new = np.arange(slots - 1, old_slots - 1, -1)  # the new slots, lowest taken first
        free[: len(new)], free[len(new) : len(new) + n_free] = new, self.free[:n_free]
        self.times, self.ids, self.cand, self.power_mw, self.flags = times, ids, cand, power_mw, flags
        self.links, self.outcome, self.order, self.free = links, outcome, order, free
        self.meta[1] = n_free + len(new)
        self.started = (times, ids, cand, power_mw, flags, order, free, self.meta)
        """The arrays air_core.start_frame takes, in its order; `ended`: those end_frame and finish_frame
        take."""
        self.ended = (times, ids, cand, power_mw, flags, order, self.meta)
        self.version = getattr(self, "version", -1) + 1
        """Incremented at each reallocation (a holder of the arrays binds them again)."""

    def live(self) -> list[int]:
        """The live slots in start order."""
        return self.order[: self.meta[0]].tolist()

    def overlapping(self, t_start_s: float, t_end_s: float, exclude: int = -1) -> list[int]:
        """Live slots (start order) of the frames on the air some time in (t_start_s, t_end_s)."""
        times = self.times
        return [s for s in self.live() if s != exclude and times[s, 0] < t_end_s and times[s, 1] > t_start_s]
