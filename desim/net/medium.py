"""The shared DSRC medium: one event per transmission, every candidate receiver at once.

At the start of a frame the medium evaluates all candidate receivers with arrays: distance
(positions extrapolated to that instant), path loss, shadowing (and optional NLOSv blockage),
fading -> received power. With a step reception model (`sinr`, `sensitivity`) its end sums the power
of every overlapping frame into the SINR at each receiver and decides by the first cause that
applies: out_of_range (infinite loss), below_sensitivity (the mean power with shadowing fails the
model even without interference), half_duplex (the receiver was sending on that radio),
channel_interval (an alternating receiver was tuned away, IEEE 1609.4), fading (fails with fading),
collision (fails only because of interference), else delivered; an error-rate model decides as
desim.net.error_reception says. Receivers beyond the candidate range are not evaluated (the default
range keeps everything down to 6 dB below the noise floor).

Cost: the listeners of each channel and their motion are cached per World step, so a frame costs one
extrapolation to its start instant (desim.geometry.Motion); with models that have compiled forms
(radio_models.compiled) a frame's links are one compiled pass with its draws taken from the channel's
stream inside it (desim.net.medium_core.frame_links), other models take the array path (`_array_links`);
the frames that may overlap are arrays (desim.net.air), so a frame's lock, busy time and CCA change at
its start, and its decoding (table models), receivers' state and CCA change at its end, are one compiled
pass each (desim.net.air_core); a reception model offering `min_power_dbm` decides mean and faded power
by one comparison each. A channel the channel engine serves (desim.net.engine) runs the same steps in
compiled code and uses `listening`, the channel's arrays and `out` only.
"""

from dataclasses import dataclass

import numpy as np

import radio_models
from desim.config import ChannelSection
from desim.geometry import as_xy
from desim.kernel.env import Kernel, Priority
from desim.net import air_core, medium_core
from desim.net.air import Air
from desim.net.batches import Aired
from desim.net.devices import ALTERNATING, DeviceTable
from desim.net.error_reception import decode_at_end
from desim.net.frames import Frame
from desim.net.listeners import INDEXED_LISTENERS, Listeners
from desim.net.step_reception import decide_by_steps
from radio_models import compiled, wave1609
from radio_models.derived import constant
from radio_models.error_rate import SIGNAL_BITS, ErrorRateModel
from radio_models.mac80211p import EIFS_EXTRA_US
from radio_models.phy80211p import SERVICE_BITS, TAIL_BITS, dbm_to_mw, thermal_noise_dbm
from radio_models.shadowing import count_blockers

SPEED_OF_LIGHT_MPS = 299_792_458.0
DB_TO_NEPER = float(np.log(10.0) / 10.0)
"""exp(P * ln 10 / 10) = 10^(P / 10): dBm to mW."""
TEN = constant(10.0)
MIN_GAIN = constant(medium_core.MIN_GAIN)
NO_ROWS, NO_IROWS, NO_BUSY = np.zeros((4, 0)), np.zeros((3, 0), np.int32), np.zeros(0, bool)
"""What the compiled passes take for a channel without CCA state (the legacy MAC), and for no
alternating receivers."""


@dataclass(slots=True)
class Transmission:
    """One frame on the air and its links to every candidate receiver; what the air keeps of it (power at
    every device, reception flags) is in its channel's `air` at `slot` while it may overlap others."""

    tx_id: int
    frame: Frame
    channel: "Channel"
    t_start_s: float
    t_end_s: float
    candidates: np.ndarray  # device indices, ascending
    distance_m: np.ndarray
    mean_rx_dbm: np.ndarray  # path loss and shadowing, no fading
    rx_dbm: np.ndarray  # with fading
    slot: int  # in channel.air
    any_alternating: bool = True  # whether a candidate may be a 1609.4 alternating device

    def flags(self) -> np.ndarray:
        """(3, candidates) detectable, locked, busy (error-rate reception; a view of the air's)."""
        return self.channel.air.flags[self.slot, :, : len(self.candidates)]


def _faded_dbm(channel: "Channel", distance_m: np.ndarray, mean_rx_dbm: np.ndarray) -> np.ndarray:
    """Received power with this frame's fading: mean + 10 log10(gain), computed in the gain's buffer."""
    rx_dbm = channel.fading.sample_gain(distance_m, channel.rng)
    np.maximum(rx_dbm, MIN_GAIN, out=rx_dbm)
    np.log10(rx_dbm, rx_dbm)
    np.multiply(rx_dbm, TEN, rx_dbm)
    np.add(rx_dbm, mean_rx_dbm, rx_dbm)
    return rx_dbm


class Channel:
    """One DSRC channel's models, the frames on its air and its busy-time accounting."""

    def __init__(self, kind: str, cfg: ChannelSection, rng: np.random.Generator):
        self.kind, self.cfg, self.rng = kind, cfg, rng
        frequency_hz = wave1609.channel_frequency_hz(cfg.number)
        self.pathloss = radio_models.create(
            cfg.pathloss.type, **{"frequency_hz": frequency_hz, **cfg.pathloss.params}
        )
        self.may_be_out_of_range = not getattr(self.pathloss, "finite", False)
        """Whether the path loss can be infinite (receivers out of range)."""
        self.shadowing = cfg.shadowing.build()
        self.position_free_shadowing = getattr(self.shadowing, "sample_links_db", None)
        """sample_links_db(n, rng) of a shadowing model that needs no positions (the same draws)."""
        self.fading = cfg.fading.build()
        self.reception = cfg.reception.build()
        self.error_rate = isinstance(self.reception, ErrorRateModel)
        """Decide by error rate and receiver state (desim.net.error_reception), else by the model's
        `received` on mean and faded power."""
        self.lock_tx = np.zeros(0, np.int64)
        """Error-rate reception: tx_id of the frame each device is locked on (-1: none)."""
        floor = getattr(self.reception, "floor_dbm", None)
        self.floor_mw = 0.0 if floor is None else dbm_to_mw(floor)
        """Frames weaker than this at a receiver have no power there (not seen)."""
        self.blockage = radio_models.create("vehicle_blockage") if cfg.vehicle_blockage else None
        compiled_links = (
            getattr(self.pathloss, "compiled", None) is not None
            and hasattr(self.shadowing, "compiled")
            and hasattr(self.fading, "compiled")
            and self.blockage is None
        )
        self.link_models = (
            (*self.pathloss.compiled, *self.shadowing.compiled, *self.fading.compiled)
            if compiled_links
            else None
        )
        """The models' compiled forms (radio_models.compiled: they need no positions), when a frame's links
        are evaluated in one compiled pass (Medium._compiled_links): no blockage; None: the array path."""
        tables = getattr(self.reception, "compiled_tables", None) if self.error_rate else None
        self.decode_tables = None if tables is None else tables(cfg.rate_mbps)
        """A table model's compiled form (decoded in desim.net.air_core.end_frame); None: the array path."""
        self.sense_state: tuple | None = None
        """What the compiled passes take of the channel's CCA (Medium._sense), kept while its arrays stay."""
        self.stream = compiled.stream(rng)
        """Where compiled code draws from `rng` (radio_models.compiled.stream)."""
        self.noise_dbm = thermal_noise_dbm(10e6, cfg.noise_figure_db)
        self.noise_mw = dbm_to_mw(self.noise_dbm)
        self.cca_mw = dbm_to_mw(cfg.cca_threshold_dbm)
        self.sensitivity_dbm = getattr(self.reception, "sensitivity_dbm", -92.0)
        least = getattr(self.reception, "min_power_dbm", None)
        self.min_power_dbm = None if least is None else constant(least(self.noise_dbm, cfg.rate_mbps))
        """Least power received without interference, if the reception model gives it."""
        self.candidate_range_m = cfg.candidate_range_m or self._default_candidate_range_m()
        self.air = Air()
        """Frames that may still overlap a frame on the air (ended less than max_duration_s ago)."""
        self.max_duration_s = 0.0
        self._set_devices(np.zeros((3, 0)))
        self.air_until_s = 0.0
        """Latest end of a frame put on the air."""
        self.device_power_dbm = np.zeros(0)
        """Per-device transmit power on this channel; NaN: the configured tx_power_dbm (RSUs and
        J2945/1 power control set their own)."""

    def _default_candidate_range_m(self) -> float:
        """Farthest distance where mean power + 3 sigma shadowing reaches 6 dB below the noise floor
        (power under that adds less than 1 dB to the noise as interference, and is never received)."""
        d = np.geomspace(1.0, 20_000.0, 4000)
        margin_db = 3.0 * getattr(self.shadowing, "sigma_db", 0.0)
        floor_dbm = min(self.noise_dbm - 6.0, self.sensitivity_dbm)
        ok = self.cfg.tx_power_dbm - self.pathloss.loss_db(d) + margin_db >= floor_dbm
        return float(d[ok].max()) if ok.any() else 1.0

    def _set_devices(self, dev_f: np.ndarray) -> None:
        self.dev_f = dev_f
        self.busy_s, self.busy_until_s, self.locked_until_s = dev_f
        """[n] s: channel busy time per device and the end of its latest busy period (the union of the
        frames it senses); error-rate reception: end of the frame each device is locked on."""

    def ensure_devices(self, n: int) -> None:
        """Room for n devices in the per-device arrays and the air."""
        if n > len(self.lock_tx):
            pad = n - len(self.lock_tx)
            self._set_devices(np.concatenate((self.dev_f, np.zeros((3, pad))), axis=1))
            self.device_power_dbm = np.concatenate((self.device_power_dbm, np.full(pad, np.nan)))
            self.lock_tx = np.concatenate((self.lock_tx, np.full(pad, -1, np.int64)))
            self.air.ensure(n)

    def consts(self, sense) -> np.ndarray:
        """The numbers desim.net.air_core's passes take (its NOISE_DBM...: the reception model's thresholds,
        NaN where it has none; the CCA's thresholds from `sense`, a ChannelSense or None)."""
        model = self.reception
        c = np.full(air_core.N_CONSTS, np.nan)
        c[air_core.NOISE_DBM], c[air_core.NOISE_MW] = self.noise_dbm, self.noise_mw
        if self.error_rate:
            c[air_core.DETECT_DBM], c[air_core.DETECT_SNR_DB] = model.detect_dbm, model.detect_snr_db
            if model.capture_margin_db is not None:
                c[air_core.CAPTURE_DB] = model.capture_margin_db
        c[air_core.CCA_MW], c[air_core.FLOOR_MW], c[air_core.DB_TO_NEPER] = (
            self.cca_mw,
            self.floor_mw,
            DB_TO_NEPER,
        )
        if sense is not None:
            c[air_core.TRACK_MW], c[air_core.PREAMBLE_MW] = sense.track_mw, sense.preamble_mw
            c[air_core.ENERGY_MW] = sense.energy_mw
        c[air_core.EIFS_EXTRA_S] = EIFS_EXTRA_US / 1e6
        return c

    def overlapping(self, t_start_s: float, t_end_s: float) -> list[int]:
        """Senders of the frames on the air some time in (t_start_s, t_end_s)."""
        return [int(self.air.ids[s, 0]) for s in self.air.overlapping(t_start_s, t_end_s)]


class Medium:
    """Both DSRC channels; `start(frame)` puts a frame on the air, `out.put(Aired)` takes it when it ends."""

    def __init__(self, kernel: Kernel, devices: DeviceTable, channels: dict[str, Channel], out, cca=None):
        """`cca`: the CCA state updated at every frame's start and end (desim.net.cca.Cca; default: none
        kept, the legacy MAC senses through `sensed_busy_until_s`)."""
        self.kernel, self.devices, self.channels, self.out = kernel, devices, channels, out
        self.cca = cca
        self.links_evaluated = 0
        self._next_tx_id = 0
        self._listeners: dict[str, Listeners] = {}

    def listening(self, channel: Channel) -> Listeners:
        """Devices present with a radio for this channel (the CCH: every device), cached per device
        table version and World step."""
        d, w = self.devices, self.devices.world
        key = (d.version, w.version, w.t_s)
        cached = self._listeners.get(channel.kind)
        if cached is None or cached.key != key:
            mask = d.present & d.has_sch if channel.kind == "sch" else d.present
            cached = self._listeners[channel.kind] = Listeners(key, d, np.flatnonzero(mask))
        return cached

    def listeners(self, channel: Channel) -> np.ndarray:
        """Device indices of `listening(channel)`."""
        return self.listening(channel).index

    def start(self, frame: Frame, duration_s: float) -> Transmission:
        """Put a frame on the air now: evaluate every candidate receiver, then its slot on the air, lock and
        CCA change in one compiled pass (desim.net.air_core.start_frame); its end is one event."""
        channel = self.channels[frame.channel]
        now, sender, devices = self.kernel.now, frame.device, self.devices
        channel.ensure_devices(devices.n)
        listening = self.listening(channel)
        power_dbm = channel.device_power_dbm[sender]
        if power_dbm != power_dbm:  # NaN: the channel's configured power
            power_dbm = channel.cfg.tx_power_dbm
        links = self._compiled_links if channel.link_models is not None else self._array_links
        cand, distance_m, mean_rx_dbm, rx_dbm = links(channel, listening, sender, now, power_dbm)
        t_end_s = now + duration_s
        if duration_s > channel.max_duration_s:
            channel.max_duration_s = duration_s
        sense, state = self._sense(channel, sender)
        while True:
            slot, channel.air_until_s, changed = air_core.start_frame(
                *channel.air.started, cand, rx_dbm, sender, self._next_tx_id, now, t_end_s,
                now - channel.max_duration_s, channel.error_rate, channel.dev_f, channel.lock_tx,
                channel.air_until_s, *state,
            )  # fmt: skip
            if slot >= 0:
                break
            channel.air.more_slots()
        tx = Transmission(
            self._next_tx_id, frame, channel, now, t_end_s, cand, distance_m, mean_rx_dbm, rx_dbm, slot,
            listening.any_alternating,
        )  # fmt: skip
        self._next_tx_id += 1
        self.links_evaluated += len(cand)
        if len(changed):
            sense.listener.on_busy(changed, now)
        self.kernel.at(t_end_s, Priority.DELIVER, "dsrc.end").callbacks.append(lambda _e: self._end(tx))
        return tx

    def _sense(self, channel: Channel, sender: int) -> tuple:
        """The channel's CCA (None without one) and what the compiled passes take of it after the channel's
        constants: (consts, has_cca, float rows, int rows, busy, watching, watch_all), grown to the
        devices."""
        if self.cca is None:
            if channel.sense_state is None:
                channel.sense_state = (channel.consts(None), False, NO_ROWS, NO_IROWS, NO_BUSY, NO_BUSY, True)
            return None, channel.sense_state
        sense = self.cca.sense[channel.kind]
        n = max(self.devices.n, sender + 1)
        if len(sense.busy) < n:
            sense.ensure(n)
        state = channel.sense_state
        if state is None or state[2] is not sense.f or state[5] is not sense.listener.watching:
            consts = channel.consts(sense) if state is None else state[0]
            state = channel.sense_state = (consts, True, sense.f, sense.i, sense.busy, *sense.watch())
        return sense, state

    def _compiled_links(self, channel: Channel, listening: Listeners, sender: int, now: float, power_dbm):
        """(candidates, distance, mean power, faded power) of a frame starting now, in one compiled pass
        (desim.net.medium_core.frame_links): the same values and draws as `_array_links`."""
        motion, range_m = listening.motion, channel.candidate_range_m
        slot = listening.slot.get(sender, -1)
        tx_z = 0j if slot >= 0 else self.devices.motion(np.array([sender])).at(now)[0]
        rows = listening.rows
        if len(rows) >= INDEXED_LISTENERS:
            if slot >= 0:
                tx_z = motion.at_rows(now, np.array([slot]))[0]
            rows = listening.near(tx_z, range_m, now)
        cand, links = medium_core.frame_links(
            motion.z0_m, motion.v, listening.half_a, motion.stop_s, max(now - motion.t0_s, 0.0), rows, slot,
            tx_z, range_m, listening.index, *channel.link_models, channel.stream, power_dbm,
        )  # fmt: skip
        distance_m, mean_rx_dbm, rx_dbm = links
        return cand, distance_m, mean_rx_dbm, rx_dbm

    def _array_links(self, channel: Channel, listening: Listeners, sender: int, now: float, power_dbm):
        """`_compiled_links` by array operations, for any models (positions for shadowing and blockage)."""
        z, tx_z, rows = self._positions(listening, sender, now, channel.candidate_range_m)
        distance_m = np.abs(np.subtract(z, tx_z, z))  # hypot; z now holds the offsets from the sender
        near = (distance_m <= channel.candidate_range_m).nonzero()[0]
        cand, distance_m = (
            listening.index.take(near if rows is None else rows.take(near)),
            distance_m.take(near),
        )
        mean_rx_dbm = channel.pathloss.loss_db(distance_m)
        np.subtract(power_dbm, mean_rx_dbm, mean_rx_dbm)
        if channel.position_free_shadowing is not None and channel.blockage is None:
            mean_rx_dbm -= channel.position_free_shadowing(len(cand), channel.rng)
        else:
            rx_xy = as_xy(np.add(z.take(near), tx_z))
            tx_xy_n = np.empty_like(rx_xy)
            tx_xy_n[:] = (tx_z.real, tx_z.imag)
            mean_rx_dbm -= channel.shadowing.sample_db(tx_xy_n, rx_xy, channel.rng)
            if channel.blockage is not None and len(cand):
                mean_rx_dbm -= self._blockage_db(channel, sender, cand, tx_xy_n, rx_xy)
        return cand, distance_m, mean_rx_dbm, _faded_dbm(channel, distance_m, mean_rx_dbm)

    def _positions(self, listening: Listeners, sender: int, now: float, range_m: float):
        """Positions x + iy at `now` of the listeners that may be candidates, the sender's, and their
        positions in `listening.index` (None: every listener, the sender's own position at infinity so
        that it is never its own candidate). Many listeners: only those the spatial index finds."""
        slot = listening.slot.get(sender)
        if len(listening.index) < INDEXED_LISTENERS:
            z = listening.motion.at(now)
            if slot is None:
                return z, self.devices.motion(np.array([sender])).at(now)[0], None
            tx_z = z[slot]
            z[slot] = np.inf
            return z, tx_z, None
        if slot is None:
            tx_z = self.devices.motion(np.array([sender])).at(now)[0]
        else:
            tx_z = listening.motion.at_rows(now, np.array([slot]))[0]
        rows = listening.near(tx_z, range_m, now)
        if slot is not None:
            rows = rows[rows != slot]
        return listening.motion.at_rows(now, rows), tx_z, rows

    def _blockage_db(self, channel, sender, cand, tx_xy_n, rx_xy) -> np.ndarray:
        w = self.devices.world
        rows = self.devices.world_rows()
        blockers = count_blockers(
            tx_xy_n,
            rx_xy,
            np.column_stack((w.x_m, w.y_m)),
            w.heading_rad,
            w.length_m,
            w.width_m,
            exclude_tx=np.full(len(cand), rows[sender]),
            exclude_rx=rows[cand],
        )
        return channel.blockage.sample_db(tx_xy_n, rx_xy, channel.rng, blockers)

    def sensed_busy_until_s(self, device: int, channel_kind: str) -> float:
        """Latest end of a frame on the air that the device senses above its CCA threshold (or sends)."""
        channel = self.channels[channel_kind]
        now, cca_mw, air = self.kernel.now, channel.cca_mw, channel.air
        latest_s = now
        for s in air.live():
            end_s = air.times[s, 1]
            if end_s > latest_s and (
                air.ids[s, 0] == device or (device < air.width and air.power_mw[s, device] >= cca_mw)
            ):
                latest_s = float(end_s)
        return latest_s

    def _end(self, tx: Transmission) -> None:
        """The frame left the air: decoded (a table model: in the compiled pass with the receivers' state
        and the CCA change, desim.net.air_core.end_frame; other models in array code, then
        air_core.finish_frame), and passed on as Aired."""
        channel, cand, now = tx.channel, tx.candidates, self.kernel.now
        sense, state = self._sense(channel, tx.frame.device)
        interval, cross = self._alternating(tx)
        air = channel.air.ended
        if channel.decode_tables is not None:
            data_bits = 8 * tx.frame.mpdu_bytes + SERVICE_BITS + TAIL_BITS  # [IEEE 802.11-2016 17.3.5]
            outcome, sinr_db, changed = air_core.end_frame(
                *air, tx.slot, now, tx.rx_dbm, tx.mean_rx_dbm, float(SIGNAL_BITS), float(data_bits),
                *channel.decode_tables, channel.stream, interval, cross, channel.may_be_out_of_range,
                *state,
            )  # fmt: skip
        else:
            overlapping = channel.air.overlapping(tx.t_start_s, tx.t_end_s, exclude=tx.slot)
            decide = decode_at_end if channel.error_rate else decide_by_steps
            outcome, sinr_db, below = decide(channel, tx, overlapping)
            changed = air_core.finish_frame(
                *air, tx.slot, now, outcome, below, tx.mean_rx_dbm, interval, cross,
                channel.may_be_out_of_range, channel.error_rate, *state,
            )  # fmt: skip
        if len(changed):
            sense.listener.on_idle(changed, now)
        arrival_s = np.divide(tx.distance_m, SPEED_OF_LIGHT_MPS)
        arrival_s += tx.t_end_s
        self.out.put(
            Aired(
                tx.frame, tx.t_start_s, tx.t_end_s, channel.cfg.number, cand, outcome, arrival_s,
                tx.distance_m, tx.mean_rx_dbm, tx.rx_dbm, sinr_db,
            )
        )  # fmt: skip

    def _alternating(self, tx: Transmission) -> tuple[np.ndarray, np.ndarray]:
        """Per candidate: alternating receivers tuned away from the channel (IEEE 1609.4), and alternating
        receivers sending on the other channel meanwhile (half duplex); empty arrays when none is
        alternating."""
        if not tx.any_alternating:
            return NO_BUSY, NO_BUSY
        cand, channel = tx.candidates, tx.channel
        alternating = self.devices.access[cand] == ALTERNATING
        if not alternating.any():
            return NO_BUSY, NO_BUSY
        interval = np.zeros(len(cand), bool)
        if not wave1609.listening(tx.t_start_s, tx.t_end_s, channel.kind, "alternating"):
            interval = alternating
        cross = np.zeros(len(cand), bool)
        for ch in self.channels.values():
            if ch is not channel:
                for sender in ch.overlapping(tx.t_start_s, tx.t_end_s):
                    cross |= (cand == sender) & alternating
        return interval, cross
