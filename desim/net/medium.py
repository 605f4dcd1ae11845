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
a reception model offering `min_power_dbm` decides mean and faded power by one comparison each.
"""

from dataclasses import dataclass

import numpy as np

import radio_models
from desim.config import ChannelSection
from desim.geometry import as_xy
from desim.kernel.env import Kernel, Priority
from desim.net import medium_core
from desim.net.batches import Aired
from desim.net.cca import NoCca
from desim.net.devices import ALTERNATING, DeviceTable
from desim.net.error_reception import decode_at_end, lock_at_start
from desim.net.frames import (
    BELOW_SENSITIVITY,
    CHANNEL_INTERVAL,
    HALF_DUPLEX,
    OUT_OF_RANGE,
    Frame,
)
from desim.net.listeners import INDEXED_LISTENERS, Listeners
from desim.net.step_reception import decide_by_steps
from radio_models import compiled, wave1609
from radio_models.derived import constant
from radio_models.error_rate import ErrorRateModel
from radio_models.phy80211p import dbm_to_mw, thermal_noise_dbm
from radio_models.shadowing import count_blockers

SPEED_OF_LIGHT_MPS = 299_792_458.0
DB_TO_NEPER = float(np.log(10.0) / 10.0)
"""exp(P * ln 10 / 10) = 10^(P / 10): dBm to mW."""
TEN = constant(10.0)
MIN_GAIN = constant(medium_core.MIN_GAIN)


@dataclass(slots=True)
class Transmission:
    """One frame on the air and what every candidate receiver got of it."""

    tx_id: int
    frame: Frame
    channel: "Channel"
    t_start_s: float
    t_end_s: float
    candidates: np.ndarray  # device indices, ascending
    distance_m: np.ndarray
    mean_rx_dbm: np.ndarray  # path loss and shadowing, no fading
    rx_dbm: np.ndarray  # with fading
    power_mw: np.ndarray  # dense over devices (0 where not a candidate), for interference
    any_alternating: bool = True  # whether a candidate may be a 1609.4 alternating device
    end_event: object = None  # the kernel event at t_end_s
    locked: np.ndarray | None = None  # error-rate reception: candidates locked on this frame
    busy: np.ndarray | None = None  # error-rate reception: candidates locked on another frame at its start
    detectable: np.ndarray | None = None  # error-rate reception: candidates that detect it without others


def _faded_dbm(channel: "Channel", distance_m: np.ndarray, mean_rx_dbm: np.ndarray) -> np.ndarray:
    """Received power with this frame's fading: mean + 10 log10(gain), computed in the gain's buffer."""
    rx_dbm = channel.fading.sample_gain(distance_m, channel.rng)
    np.maximum(rx_dbm, MIN_GAIN, out=rx_dbm)
    np.log10(rx_dbm, rx_dbm)
    np.multiply(rx_dbm, TEN, rx_dbm)
    np.add(rx_dbm, mean_rx_dbm, rx_dbm)
    return rx_dbm


class Channel:
    """One DSRC channel's models, recent transmissions and busy-time accounting."""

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
        self.locked_until_s = np.zeros(0)
        """Error-rate reception: end of the frame each device is locked on."""
        self.lock_tx = np.zeros(0, np.int64)
        """Error-rate reception: tx_id of the frame each device is locked on (-1: none)."""
        floor = getattr(self.reception, "floor_dbm", None)
        self.floor_mw = 0.0 if floor is None else dbm_to_mw(floor)
        """Frames weaker than this at a receiver have no power there (not seen)."""
        self.blockage = radio_models.create("vehicle_blockage") if cfg.vehicle_blockage else None
        self.compiled_links = (
            getattr(self.pathloss, "compiled", None) is not None
            and hasattr(self.shadowing, "compiled")
            and hasattr(self.fading, "compiled")
            and self.blockage is None
        )
        """Whether a frame's links are evaluated in one compiled pass (Medium._compiled_links): models with
        compiled forms (radio_models.compiled: they need no positions), no blockage."""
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
        self.recent: list[Transmission] = []
        """Frames that may still overlap a frame on the air (ended less than max_duration_s ago)."""
        self.max_duration_s = 0.0
        self.busy_s = np.zeros(0)
        self.busy_until_s = np.zeros(0)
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

    def ensure_devices(self, n: int) -> None:
        if len(self.busy_s) < n:
            pad = n - len(self.busy_s)
            self.busy_s = np.concatenate((self.busy_s, np.zeros(pad)))
            self.busy_until_s = np.concatenate((self.busy_until_s, np.zeros(pad)))
            self.device_power_dbm = np.concatenate((self.device_power_dbm, np.full(pad, np.nan)))
            self.locked_until_s = np.concatenate((self.locked_until_s, np.zeros(pad)))
            self.lock_tx = np.concatenate((self.lock_tx, np.full(pad, -1, np.int64)))

    def keep_recent(self, tx: "Transmission", duration_s: float) -> None:
        """Add a frame to `recent`, dropping those that can no longer overlap a frame on the air."""
        if duration_s > self.max_duration_s:
            self.max_duration_s = duration_s
        horizon_s = tx.t_start_s - self.max_duration_s
        recent = self.recent
        if recent and recent[0].t_end_s <= horizon_s:
            self.recent = recent = [o for o in recent if o.t_end_s > horizon_s]
        recent.append(tx)

    def overlapping(self, t_start_s: float, t_end_s: float, exclude=None) -> list[Transmission]:
        return [
            o for o in self.recent if o is not exclude and o.t_start_s < t_end_s and o.t_end_s > t_start_s
        ]


class Medium:
    """Both DSRC channels; `start(frame)` puts a frame on the air, `out.put(Aired)` takes it when it ends."""

    def __init__(self, kernel: Kernel, devices: DeviceTable, channels: dict[str, Channel], out, cca=None):
        """`cca`: told of every frame's start and end (desim.net.cca.Cca; default: nothing kept)."""
        self.kernel, self.devices, self.channels, self.out = kernel, devices, channels, out
        self.cca = cca or NoCca()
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
        """Put a frame on the air now: evaluate every candidate receiver; its end is one event."""
        channel = self.channels[frame.channel]
        now, sender, devices = self.kernel.now, frame.device, self.devices
        channel.ensure_devices(devices.n)
        listening = self.listening(channel)
        power_dbm = channel.device_power_dbm[sender]
        if power_dbm != power_dbm:  # NaN: the channel's configured power
            power_dbm = channel.cfg.tx_power_dbm
        links = self._compiled_links if channel.compiled_links else self._array_links
        cand, distance_m, mean_rx_dbm, rx_dbm, power_mw = links(channel, listening, sender, now, power_dbm)
        t_end_s = now + duration_s
        tx = Transmission(
            self._next_tx_id,
            frame,
            channel,
            now,
            t_end_s,
            cand,
            distance_m,
            mean_rx_dbm,
            rx_dbm,
            power_mw,
            listening.any_alternating,
        )
        self._next_tx_id += 1
        self.links_evaluated += len(cand)
        if channel.error_rate:
            lock_at_start(channel, tx, [o for o in channel.recent if o.t_end_s > now])
        channel.air_until_s = medium_core.account_busy(
            channel.busy_s, channel.busy_until_s, power_mw, cand, channel.cca_mw, frame.device, now, t_end_s,
            channel.air_until_s,
        )  # fmt: skip
        channel.keep_recent(tx, duration_s)
        self.cca.on_start(tx)
        tx.end_event = self.kernel.at(t_end_s, Priority.DELIVER, "dsrc.end")
        tx.end_event.callbacks.append(lambda _e: self._end(tx))
        return tx

    def _compiled_links(self, channel: Channel, listening: Listeners, sender: int, now: float, power_dbm):
        """(candidates, distance, mean power, faded power, power (mW) at every device) of a frame starting
        now, in one compiled pass (desim.net.medium_core.frame_links): the same values and draws as
        `_array_links`."""
        motion, range_m = listening.motion, channel.candidate_range_m
        slot = listening.slot.get(sender, -1)
        tx_z = 0j if slot >= 0 else self.devices.motion(np.array([sender])).at(now)[0]
        rows = listening.rows
        if len(rows) >= INDEXED_LISTENERS:
            if slot >= 0:
                tx_z = motion.at_rows(now, np.array([slot]))[0]
            rows = listening.near(tx_z, range_m, now)
        cand, links, power_mw = medium_core.frame_links(
            motion.z0_m, motion.v, listening.half_a, motion.stop_s, max(now - motion.t0_s, 0.0), rows, slot,
            tx_z, range_m, listening.index, *channel.pathloss.compiled, *channel.shadowing.compiled,
            *channel.fading.compiled, channel.stream, power_dbm, self.devices.n, DB_TO_NEPER,
            channel.floor_mw,
        )  # fmt: skip
        distance_m, mean_rx_dbm, rx_dbm = links
        return cand, distance_m, mean_rx_dbm, rx_dbm, power_mw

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
        rx_dbm = _faded_dbm(channel, distance_m, mean_rx_dbm)
        power_mw = medium_core.start_powers(rx_dbm, cand, self.devices.n, DB_TO_NEPER, channel.floor_mw)
        return cand, distance_m, mean_rx_dbm, rx_dbm, power_mw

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
        now, cca_mw = self.kernel.now, channel.cca_mw
        latest_s = now
        for o in channel.recent:
            if o.t_end_s > latest_s and (
                o.frame.device == device or (device < len(o.power_mw) and o.power_mw[device] >= cca_mw)
            ):
                latest_s = o.t_end_s
        return latest_s

    def _end(self, tx: Transmission) -> None:
        channel, cand = tx.channel, tx.candidates
        t_start_s, t_end_s = tx.t_start_s, tx.t_end_s
        overlapping = [
            o for o in channel.recent if o is not tx and o.t_start_s < t_end_s and o.t_end_s > t_start_s
        ]
        decide = decode_at_end if channel.error_rate else decide_by_steps
        outcome, sinr_db, below = decide(channel, tx, overlapping)
        outcome = self._receiver_state(tx, overlapping, outcome, below)
        self.cca.on_end(tx, outcome)
        arrival_s = np.divide(tx.distance_m, SPEED_OF_LIGHT_MPS)
        arrival_s += t_end_s
        self.out.put(
            Aired(
                tx.frame,
                t_start_s,
                t_end_s,
                channel.cfg.number,
                cand,
                outcome,
                arrival_s,
                tx.distance_m,
                tx.mean_rx_dbm,
                tx.rx_dbm,
                sinr_db,
            )
        )

    def _receiver_state(self, tx: Transmission, overlapping: list, outcome: np.ndarray, below: np.ndarray):
        """Causes over the link's: channel interval (an alternating receiver tuned away), half duplex (it
        was sending), then `below` sensitivity (mean power for the step models, this frame's power for
        error-rate ones) and out of range."""
        channel, cand = tx.channel, tx.candidates
        n = len(cand)
        alternating = None
        if tx.any_alternating:
            alternating = self.devices.access[cand] == ALTERNATING
            if not alternating.any():
                alternating = None
        if alternating is not None and not wave1609.listening(
            tx.t_start_s, tx.t_end_s, channel.kind, "alternating"
        ):
            outcome[alternating] = CHANNEL_INTERVAL
        for o in overlapping:  # a few frames at most; the candidates are in ascending order
            i = cand.searchsorted(o.frame.device)
            if i < n and cand[i] == o.frame.device:
                outcome[i] = HALF_DUPLEX
        if alternating is not None:
            for ch in self.channels.values():
                if ch is not channel:
                    for o in ch.overlapping(tx.t_start_s, tx.t_end_s):
                        outcome[(cand == o.frame.device) & alternating] = HALF_DUPLEX
        outcome[below] = BELOW_SENSITIVITY
        if channel.may_be_out_of_range:
            outcome[~np.isfinite(tx.mean_rx_dbm)] = OUT_OF_RANGE
        return outcome
