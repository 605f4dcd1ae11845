"""The channel engine: a DSRC channel's EDCA access, frames and frame ends run in compiled code
(desim.net.engine_core) instead of SimPy events and Python per frame, with the same results.

`ChannelEngine` is the channel's MAC (EdcaMac's interface: `enqueue(frame)`). Registered in the kernel's
`engines` (by desim.net.dsrc.DsrcPath), it has the kernel call `advance` before each of the kernel's own
events (desim.kernel.env.Kernel.step), so the engine's events (a countdown's expiry at Priority.SEND, a
frame's end at Priority.DELIVER) interleave with the kernel's exactly as SimPy events would: same time,
priority, then the kernel's shared event ids. At each frame's end the engine returns and the frame is
passed on as an Aired, at its time, as Medium._end does; except a quiet frame (one whose end no part
receives: `defer`), which ends into the engine's journal, completed in bulk later by whoever deferred it
(desim.net.dsrc_reception). A plan of quiet BSMs (`plan`, desim.net.senders.planned_bsm) is served by
the engine at its instants, each an event of its own with the eid the BSM schedule's wait would take.

Used where its compiled parts cover the channel (`serves`): the EDCA MAC (either contention), a table
reception model (ns3_table), path loss, shadowing and fading with compiled forms, continuous access for
every device (no IEEE 1609.4 alternating radios) and no event trace; any other channel keeps EdcaMac and
Medium's Python path (design choice: the engine covers the default radio and the ns-3 presets).
"""

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from desim.kernel.env import Kernel
from desim.net import engine_core as core
from desim.net.batches import Aired
from desim.net.cca import ChannelSense
from desim.net.edca import BACKOFF_BLOCK, aifs_us, functions
from desim.net.frames import Frame, Message
from desim.net.mac import Airtimes, queue_drop
from desim.net.medium import SPEED_OF_LIGHT_MPS, Channel, Medium
from radio_models import compiled
from radio_models.mac80211p import EDCA
from radio_models.phy80211p import SERVICE_BITS, TAIL_BITS

FIRST_FRAMES = 64
"""Frame slots at first (frames queued or on the air at once); doubled when all are taken."""
JOURNAL_FRAMES = 1024
"""Quiet frames the journal holds before they are completed (our choice: the tap's block)."""


class Journal(NamedTuple):
    """Quiet frames of one engine in end order: per frame (F), per candidate (C, frames in order)."""

    frames: list[Frame]
    channel: int
    n_candidates: np.ndarray
    seq: np.ndarray
    """(F,) the frames' numbers in end order across the medium's engines."""
    times_s: np.ndarray
    """(F, 2) start and end."""
    candidates: np.ndarray
    outcome: np.ndarray
    """(C,) the medium's outcome codes."""
    links: np.ndarray
    """(3, C) distance (m), received power (dBm, fading included), SINR (dB)."""


class PlannedFrame(NamedTuple):
    """A BSM of a plan, in its frame slot until its instant gives it a message id (`frame`)."""

    vehicle_id: str
    device: int
    payload: bytes
    mpdu_bytes: int
    ac: str

    def frame(self, msg_id: int, t_s: float, kind: str) -> Frame:
        """The Frame the BSM schedule's handler would have queued at t_s (desim.net.senders.bsm)."""
        return Frame(Message(msg_id, "bsm", self.vehicle_id, t_s, self.payload), self.device, kind, self.ac,
                     self.mpdu_bytes, t_s)  # fmt: skip


def serves(channel: Channel, kernel: Kernel, access_modes: tuple[str, ...]) -> bool:
    """Whether the engine covers this channel (module docstring)."""
    return (
        channel.cfg.mac == "edca"
        and channel.decode_tables is not None
        and channel.link_models is not None
        and all(mode == "continuous" for mode in access_modes)
        and kernel.trace is None
    )


class ChannelEngine:
    """The MAC, medium and CCA of one channel in compiled code (module docstring)."""

    def __init__(self, kernel: Kernel, medium: Medium, channel_kind: str, rng, *, sense: ChannelSense, **kw):
        """`rng`: numpy Generator of the backoffs. Keywords as EdcaMac's: `queue_limit`, `tap` (takes the
        Transmitted record of a frame dropped at a full queue), `contention` (CONTENTIONS); `seq`: a (1,)
        int64 cell shared by the medium's engines (numbers their quiet frames in end order)."""
        self.kernel, self.medium, self.kind, self.rng, self.sense = kernel, medium, channel_kind, rng, sense
        self.channel = channel = medium.channels[channel_kind]
        self.queue_limit, self.tap = kw["queue_limit"], kw["tap"]
        contention = kw.get("contention", "edca")
        params = functions(contention)
        self.function_of = {ac: (0 if contention == "dcf" else i) for i, ac in enumerate(EDCA)}
        """Access category -> EDCA function index (one function for all with DCF)."""
        self.channel_number = channel.cfg.number
        self.airtimes = Airtimes(channel.cfg.rate_mbps)
        ints, reals = np.zeros(core.N_INTS, np.int64), np.zeros(core.N_REALS)
        ints[core.I_FIRST_BOUNDARY] = 1 if contention == "dcf" else 0
        ints[core.I_QUEUE_LIMIT] = self.queue_limit
        ints[core.I_OUT_OF_RANGE] = channel.may_be_out_of_range
        pathloss, pathloss_params, shadowing, sigma_db, fading, bounds, shapes = channel.link_models
        ints[core.I_PATHLOSS], ints[core.I_SHADOWING], ints[core.I_FADING] = pathloss, shadowing, fading
        reals[core.R_TX_POWER], reals[core.R_RANGE] = channel.cfg.tx_power_dbm, channel.candidate_range_m
        xp0, fp0, xp1, fp1, floor = channel.decode_tables
        reals[core.R_FLOOR], reals[core.R_SIGMA] = floor, sigma_db
        self.ints, self.reals = ints, reals
        self.state = core.make(
            ints, reals, np.array([aifs_us(p) for p in params.values()], np.int64),
            np.array([p.cw_min for p in params.values()], np.int64), compiled.stream(rng), pathloss_params,
            bounds, shapes, channel.stream, xp0, fp0, xp1, fp1, self.queue_limit, len(params), BACKOFF_BLOCK,
            kw.get("seq", np.zeros(1, np.int64)),
        )  # fmt: skip
        self.consts = channel.consts(sense)
        self.frames: list[Frame | None] = []
        """Frame slot -> the frame queued or on the air there."""
        self._free: list[int] = []
        self.head = (np.inf, 0, 0)
        """(t, priority, eid) of the engine's next event."""
        self._bound: tuple = ()
        self._listeners = None
        self._room = (0, 0)
        """(devices, frame slots) the engine has room for."""
        self._key: tuple = ()
        """What `_sync` last bound for (device table, World step, air arrays, frame slots)."""
        self._quiet = self._complete = None
        self._devices, self._world, self._air = medium.devices, medium.devices.world, channel.air
        """What `_sync` reads (the objects stay; their arrays and versions change)."""
        self._world_key: tuple = ()
        """(World version, World time) the I_WORLD_STAMP was counted at (a plan stops where it changes)."""
        self._plan_slots = np.zeros(0, np.int64)
        self._plan_first = np.zeros(1, np.int64)
        self._returned: Callable[[int, int], None] | None = None

    def defer(self, quiet, complete) -> None:
        """Frames of the classes `quiet(cls)` names end into the journal (no Python at their end);
        `complete()` takes them (`journal`) when it holds JOURNAL_FRAMES."""
        self._quiet, self._complete = quiet, complete

    @property
    def journal_frames(self) -> int:
        """Quiet frames in the journal."""
        return int(self.ints[core.I_JOURNAL_FRAMES])

    def journal(self) -> "Journal | None":
        """The quiet frames ended since the last call (None: none), their frame slots freed."""
        if not self.journal_frames:
            return None
        slots, times, cand, outcome, links = core.journal(self.state)
        fs = slots[:, 0].tolist()
        frames = [self.frames[i] for i in fs]
        planned = [k for k, f in enumerate(frames) if type(f) is PlannedFrame]
        if planned:
            msg_ids, t_s = core.planned(self.state, slots[planned, 0])
            for k, msg_id, t in zip(planned, msg_ids.tolist(), t_s.tolist(), strict=True):
                frames[k] = frames[k].frame(msg_id, t, self.kind)
        self._release(fs)
        return Journal(frames, self.channel_number, slots[:, 1], slots[:, 2], times, cand, outcome, links)

    @property
    def links_evaluated(self) -> int:
        return int(self.ints[core.I_LINKS])

    def enqueue(self, frame: Frame) -> None:
        """EdcaMac.enqueue (desim.net.engine_core.enqueue); a frame dropped at a full queue goes to the
        tap."""
        fs = self._frame_slot(frame)
        self._sync()
        now, ids = self.kernel.now, self.kernel._eid
        bits, airtime_s = self._bits_and_airtime(frame.mpdu_bytes)
        code, ids.value, self.head = core.enqueue(
            self.state, frame.device, self.function_of[frame.ac], fs, bits, airtime_s,
            self._quiet is not None and self._quiet(frame.message.cls), now, ids.value,
        )  # fmt: skip
        if code == core.DROPPED:
            self._dropped(fs, frame, now)
        self._forget_cleared()

    def _bits_and_airtime(self, mpdu_bytes: int) -> tuple[float, float]:
        """A frame's bits after its SIGNAL field (SERVICE, MPDU, tail) and its airtime at the channel's
        rate."""
        return float(8 * mpdu_bytes + SERVICE_BITS + TAIL_BITS), self.airtimes.of(mpdu_bytes)

    def _dropped(self, fs: int, frame: Frame, t_s: float) -> None:
        """A frame dropped at a full queue: its slot freed, its Transmitted record to the tap."""
        self._release([fs])
        self.tap.put(queue_drop(frame, self.channel_number, t_s))

    def _release(self, slots) -> None:
        """Free frame slots (their frames ended, were dropped or given up)."""
        for fs in slots:
            self.frames[fs] = None
        self._free.extend(slots)

    def plan(self, bsms: list[PlannedFrame], first: np.ndarray, times_s: np.ndarray, msg_ids: np.ndarray,
             serve_first: bool, returned: Callable[[int, int], None]) -> None:  # fmt: skip
        """Serve quiet BSMs at their instants (instant j: `times_s[j]` as given to Kernel.at, its BSMs
        bsms[first[j]:first[j + 1]] in order), message ids from the (1,) cell `msg_ids`; the first at once
        if `serve_first`. `returned(code, j)` hears core.PLAN_RETURN after the last instant and
        core.PLAN_STOP at an instant reached after the World changed (not served; the plan's frames
        from it on are given up)."""
        slots = np.array([self._frame_slot(b) for b in bsms], np.int64)
        self._plan_slots, self._plan_first, self._returned = slots, first, returned
        p_bsm = np.column_stack((
            np.fromiter((b.device for b in bsms), np.int64, len(bsms)),
            np.fromiter((self.function_of[b.ac] for b in bsms), np.int64, len(bsms)),
            slots,
        ))  # fmt: skip
        p_f = np.array([self._bits_and_airtime(b.mpdu_bytes) for b in bsms]).reshape(-1, 2)
        self._sync()
        ids = self.kernel._eid
        ids.value, self.head = core.plan(
            self.state, p_bsm, p_f, first, times_s, msg_ids, self.kernel.now, ids.value, serve_first
        )
        if serve_first:  # served now, by a call bounded before every event left at this instant
            self.advance((self.kernel.now, -1, 0))

    def _served(self, j: int) -> None:
        """After instant j of the plan: its dropped BSMs recorded (as `enqueue` does), the last one heard."""
        dropped = core.drops(self.state)
        if len(dropped):
            slots = self._plan_slots[dropped]
            msg_ids, t_s = core.planned(self.state, slots)
            for fs, msg_id, t in zip(slots.tolist(), msg_ids.tolist(), t_s.tolist(), strict=True):
                self._dropped(fs, self.frames[fs].frame(msg_id, t, self.kind), t)
        if j + 1 == len(self._plan_first) - 1:
            self._returned(core.PLAN_RETURN, j)

    def _stopped(self, j: int) -> None:
        """Instant j came after the World changed: its frame slots and the later ones freed, heard."""
        self._release(self._plan_slots[self._plan_first[j] :].tolist())
        self._returned(core.PLAN_STOP, j)

    def advance(self, until: tuple) -> None:
        """Process the engine's events before `until` (a (t, priority, eid) key) up to the first frame's end,
        passed on (Medium.out) at its time, or a plan's instant Python must see."""
        kernel = self.kernel
        ids = kernel._eid
        slot, short = core.NEED_SLOTS, False
        while slot == core.NEED_SLOTS:
            if short:  # a plan's instant needs more free slots than _sync keeps
                self._air.more_slots()
            self._sync()  # a free slot on the air
            slot, fs, t_s, ids.value, self.head = core.advance(self.state, *until, ids.value)
            short = True
        if slot >= 0:
            kernel._now = t_s
            self._put(slot, fs)
        elif slot == core.PLAN_RETURN:
            kernel._now = t_s
            self._served(fs)
        elif slot == core.PLAN_STOP:
            kernel._now = t_s
            self._stopped(fs)
        if self.journal_frames >= JOURNAL_FRAMES:  # (a plan's instants may fill it with no return else)
            self._complete()
        self._forget_cleared()

    def _put(self, slot: int, fs: int) -> None:
        """The ended frame in `slot` as Aired (Medium._end's record), its frame slot freed."""
        air = self.channel.air
        frame = self.frames[fs]
        self._release([fs])
        n = air.ids[slot, 2]
        t_start_s, t_end_s = air.times[slot].tolist()
        links = air.links[slot, :, :n].copy()
        arrival_s = np.divide(links[0], SPEED_OF_LIGHT_MPS)
        arrival_s += t_end_s
        self.medium.out.put(
            Aired(
                frame, t_start_s, t_end_s, self.channel_number, air.cand[slot, :n].copy(),
                air.outcome[slot, :n].copy(), arrival_s, links[0], links[1], links[2], links[3],
            )
        )  # fmt: skip

    def _frame_slot(self, frame: Frame) -> int:
        if not self._free:
            n = len(self.frames)
            self.frames.extend([None] * max(FIRST_FRAMES, n))
            self._free.extend(range(len(self.frames) - 1, n - 1, -1))
        fs = self._free.pop()
        self.frames[fs] = frame
        return fs

    def _forget_cleared(self) -> None:
        """Free the frame slots of a departed device's queues (engine_core._expire)."""
        if self.ints[core.I_CLEARED]:
            self._release(core.cleared(self.state).tolist())

    def _sync(self) -> None:
        """Give the engine room for every device and frame slot, a free slot on the air, the arrays Python
        reallocated since the last call and the listeners of the current World step (all unchanged while
        the device table, the World step, the air's arrays and the frame slots are)."""
        devices, world, air = self._devices, self._world, self._air
        key = (devices.version, world.version, world.t_s, air.version, len(self.frames))
        if key == self._key and air.meta[1]:
            return
        self._resync()
        self._key = (devices.version, world.version, world.t_s, air.version, len(self.frames))

    def _resync(self) -> None:
        world = self._world
        if (world.version, world.t_s) != self._world_key:
            self._world_key = (world.version, world.t_s)
            self.ints[core.I_WORLD_STAMP] += 1
        channel, devices, sense = self.channel, self.medium.devices, self.sense
        n = devices.n
        channel.ensure_devices(n)
        if len(sense.busy) < n:
            sense.ensure(n)
        air = channel.air
        if air.meta[1] == 0:
            air.more_slots()
        room = (n, len(self.frames))
        if room != self._room:
            core.grow(self.state, *room)
            self._room = room
        bound = (devices.present, channel.lock_tx, sense.f, air.version)
        if len(bound) != len(self._bound) or any(a is not b for a, b in zip(bound, self._bound, strict=True)):
            core.bind(
                self.state, devices.present, channel.device_power_dbm, channel.dev_f, channel.lock_tx,
                sense.f, sense.i, sense.busy, self.consts, air.times, air.ids, air.cand, air.power_mw,
                air.flags, air.order, air.free, air.meta, air.links, air.outcome,
            )  # fmt: skip
            self._bound = bound
        listening = self.medium.listening(channel)
        if listening is not self._listeners:
            motion = listening.motion
            row_of = np.full(n, -1, np.int64)
            row_of[listening.index] = np.arange(len(listening.index))
            core.bind_listeners(
                self.state, motion.z0_m, motion.v, listening.half_a, motion.stop_s, motion.t0_s,
                listening.rows, listening.index, row_of,
            )  # fmt: skip
            self._listeners = listening
