"""Delivery at a receiver: decode once, drop stale copies (thesis 6.1.1), time the hand-over to the host.

At each receiver a copy is accepted only if it is newer than the last accepted message of that sender
and class (for a simulated BSM: of the vehicle it reports), or is the full-resolution correction of the
low-resolution copy of the same generation; other copies become `stale`. A payload is decoded (once
per message) only if an application subscribes to its class; one that fails is `decode_error`.
Accepted deliveries go to the RSU relay when the receiver is an RSU, else to the subscriptions.
"""

import numba
import numpy as np

from desim.net.batches import Delivered
from desim.net.frames import DECODE_ERROR, DELIVERED, STALE, Message
from radio_models import compiled

RESOLUTION_CODE = {"low": 1, "full": 2}


DRAW_BLOCK = 4096
"""Host latencies drawn at once (our choice: a few frames' worth of a dense road's receptions)."""
FORGET_AFTER_S = 10.0
"""A device that left is forgotten this long after (its matrix slot reused): longer than any copy of
its messages takes to arrive on any path (our choice; cellular hops are tens of ms, thesis Table 5)."""


class StaleFilter:
    """Last accepted generation time and resolution per (sender, receiver) device pair, per class;
    simulated BSMs per (receiver, tracked vehicle they report), as an AV sends several at once.

    The matrices are indexed by slots, not device indices (those are never reused): a device takes a
    slot at its first message and gives it back FORGET_AFTER_S after it left (forget()), so memory is
    bounded by the devices present at once, not by every device of the run."""

    def __init__(self):
        self._t_gen: dict[str, np.ndarray] = {}  # class -> [sender slot, receiver slot]
        self._res: dict[str, np.ndarray] = {}
        self._keyed: dict[str, dict[int, tuple[float, int]]] = {}
        self._keyed_newest_s: dict[str, float] = {}  # key -> newest generation time filtered
        self._keyed_swept_s = -np.inf
        self._slot_of = np.full(0, -1, dtype=np.int64)  # device index -> slot, -1: none yet
        self._free: list[int] = []
        self._n_slots = 0
        self._leaving: list[tuple[float, int]] = []  # (left at s, device) not yet forgotten

    def _slots(self, devices: np.ndarray) -> np.ndarray:
        """Slots of device indices, given to the devices that have none yet."""
        try:
            slots = self._slot_of[devices]
        except IndexError:  # a device index past the table: grow it
            grown = np.full(max(int(devices.max()) + 1, 2 * len(self._slot_of)), -1, dtype=np.int64)
            grown[: len(self._slot_of)] = self._slot_of
            self._slot_of = grown
            slots = self._slot_of[devices]
        if len(slots) and slots.min() >= 0:
            return slots
        for i in np.flatnonzero(slots < 0).tolist():
            device = int(devices[i])
            if self._slot_of[device] < 0:
                self._slot_of[device] = self._free.pop() if self._free else self._new_slot()
            slots[i] = self._slot_of[device]
        return slots

    def _new_slot(self) -> int:
        self._n_slots += 1
        return self._n_slots - 1

    def forget(self, device: int, t_s: float) -> None:
        """`device` left at t_s; devices that left FORGET_AFTER_S before it give their slot back."""
        self._leaving.append((t_s, device))
        while self._leaving and self._leaving[0][0] <= t_s - FORGET_AFTER_S:
            _, gone = self._leaving.pop(0)
            if gone < len(self._slot_of) and self._slot_of[gone] >= 0:
                slot = int(self._slot_of[gone])
                for cls, t in self._t_gen.items():
                    if slot < len(t):
                        t[slot, :], t[:, slot] = -np.inf, -np.inf
                        self._res[cls][slot, :], self._res[cls][:, slot] = 0, 0
                self._slot_of[gone] = -1
                self._free.append(slot)

    def _grow(self, cls: str, n: int) -> None:
        t, r = self._t_gen.get(cls), self._res.get(cls)
        if t is None or len(t) < n:
            size = max(n, 2 * (0 if t is None else len(t)), 16)
            new_t, new_r = np.full((size, size), -np.inf), np.zeros((size, size), dtype=np.int8)
            if t is not None:
                new_t[: len(t), : len(t)], new_r[: len(r), : len(r)] = t, r
            self._t_gen[cls], self._res[cls] = new_t, new_r

    def accept(
        self, cls: str, sender: int, receivers: np.ndarray, t_gen_s: float, resolution: str
    ) -> np.ndarray:
        """Boolean per receiver (device indices): accepted (and remembered) or stale."""
        delivered = np.full(len(receivers), DELIVERED, np.int8)
        receivers = np.asarray(receivers, dtype=np.int64)
        return self.mark_stale(delivered, cls, sender, receivers, t_gen_s, resolution) == DELIVERED

    def mark_stale(
        self,
        outcome: np.ndarray,
        cls: str,
        sender: int,
        receivers: np.ndarray,
        t_gen_s: float,
        resolution: str,
    ) -> np.ndarray:
        """`accept` applied to the delivered ones of `outcome` (per receiver of `receivers`): a copy with the
        stale ones marked, in one compiled pass over the receptions (`outcome` itself if none was
        delivered). Senders and receivers that have slots already take one compiled call."""
        code = RESOLUTION_CODE[resolution]
        t = self._t_gen.get(cls)
        slot = self._slot_of[sender] if sender < len(self._slot_of) else -1
        if t is not None and 0 <= slot < len(t):
            out, known = _mark_stale_known(
                outcome, receivers, self._slot_of, t[slot], self._res[cls][slot], t_gen_s, code
            )
            if known:
                return out
        sender_t, sender_r, slots = self._rows(cls, sender, receivers[outcome == DELIVERED])
        if len(slots) == 0:
            return outcome
        return _mark_stale(outcome, slots, sender_t, sender_r, t_gen_s, code)

    def mark_stale_all(
        self, outcome: np.ndarray, receivers: np.ndarray, n: np.ndarray, messages: list[Message], senders
    ) -> np.ndarray:
        """`mark_stale` of consecutive messages' receptions (n per message, in order; `senders` their
        device indices), as one call per message marks them; a copy. Runs of a class whose senders and
        receivers all have slots take one compiled call."""
        out = outcome.copy()
        bounds = np.zeros(len(n) + 1, np.int64)
        np.cumsum(n, out=bounds[1:])
        t_gen_s = np.fromiter((m.t_gen_s for m in messages), float, len(messages))
        codes = np.fromiter((RESOLUTION_CODE[m.resolution] for m in messages), np.int8, len(messages))
        k = 0
        while k < len(messages):
            cls = messages[k].cls
            t = self._t_gen.get(cls)
            if t is not None:
                end = k + 1
                while end < len(messages) and messages[end].cls == cls:
                    end += 1
                k = _mark_stale_run(out, receivers, bounds, k, end, senders, t_gen_s, codes, self._slot_of, t,
                                    self._res[cls])  # fmt: skip
                if k == end:
                    continue
            m, at = messages[k], slice(bounds[k], bounds[k + 1])
            out[at] = self.mark_stale(out[at], cls, int(senders[k]), receivers[at], m.t_gen_s, m.resolution)
            k += 1
        return out

    def _rows(
        self, cls: str, sender: int, receivers: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The sender's rows of the class's matrices (views) and the receivers' slots (given if new)."""
        slot = self._slot_of[sender] if sender < len(self._slot_of) else -1
        sender = int(slot) if slot >= 0 else int(self._slots(np.array([sender]))[0])
        receivers = self._slots(receivers)
        self._grow(cls, max(sender, int(receivers.max(initial=0))) + 1)
        return self._t_gen[cls][sender], self._res[cls][sender], receivers

    def accept_keyed(self, key: str, receivers: np.ndarray, t_gen_s: float, resolution: str) -> np.ndarray:
        """`accept` for a sender named by a key (a simulated BSM's tracked vehicle)."""
        if t_gen_s - self._keyed_swept_s >= FORGET_AFTER_S:
            self._forget_keys(t_gen_s)
        self._keyed_newest_s[key] = max(self._keyed_newest_s.get(key, -np.inf), t_gen_s)
        last = self._keyed.setdefault(key, {})
        code = RESOLUTION_CODE[resolution]
        ok = np.zeros(len(receivers), dtype=bool)
        for i, receiver in enumerate(receivers.tolist()):
            t, r = last.get(receiver, (-np.inf, 0))
            if t_gen_s > t or (t_gen_s == t and code > r):
                ok[i] = True
                last[receiver] = (t_gen_s, code)
        return ok

    def _forget_keys(self, t_s: float) -> None:
        """Forget the keys with no message generated in the FORGET_AFTER_S before t_s: no copy of theirs can
        arrive after that long, so any later one is newer than all that is forgotten (keys are vehicles,
        which have no device to be forgotten with)."""
        self._keyed_swept_s = t_s
        old = [key for key, newest_s in self._keyed_newest_s.items() if newest_s < t_s - FORGET_AFTER_S]
        for key in old:
            del self._keyed[key], self._keyed_newest_s[key]


@numba.njit(cache=True)
def _mark_stale(outcome, slots, sender_t, sender_r, t_gen_s, code):
    """A copy of `outcome` whose delivered receptions (in order; their receivers' slots `slots`) older than
    the last accepted of the sender at their receiver become STALE; the accepted ones are remembered."""
    out = outcome.copy()
    j = 0
    for i in range(len(out)):
        if out[i] != DELIVERED:
            continue
        _judge(out, i, slots[j], sender_t, sender_r, t_gen_s, code)
        j += 1
    return out


@compiled.leaf
def _judge(out, i, s, sender_t, sender_r, t_gen_s, code):
    """Delivered reception i at the receiver of slot s: remembered if newer than the sender's last
    accepted there (or its full-resolution correction), else STALE."""
    if t_gen_s > sender_t[s] or (t_gen_s == sender_t[s] and code > sender_r[s]):
        sender_t[s] = t_gen_s
        sender_r[s] = code
    else:
        out[i] = STALE


@numba.njit(cache=True)
def _mark_stale_known(outcome, receivers, slot_of, sender_t, sender_r, t_gen_s, code):
    """`_mark_stale` when every delivered reception's receiver has a slot within the sender's row
    (`slot_of`: device -> slot): (the outcomes, True); else (`outcome`, False) and nothing changed."""
    slots = np.empty(len(outcome), np.int64)
    k = 0
    for i in range(len(outcome)):
        if outcome[i] == DELIVERED:
            d = receivers[i]
            if d >= len(slot_of) or slot_of[d] < 0 or slot_of[d] >= len(sender_t):
                return outcome, False
            slots[k] = slot_of[d]
            k += 1
    if k == 0:
        return outcome, True
    return _mark_stale(outcome, slots[:k], sender_t, sender_r, t_gen_s, code), True


@compiled.leaf
def _mark_stale_run(out, receivers, bounds, k0, k1, senders, t_gen_s, codes, slot_of, t, r):
    """`_mark_stale_known` of messages k0..k1-1 in order (receptions bounds[k]:bounds[k + 1] of `out`,
    marked in place), up to the first whose sender or a delivered receiver has no slot within the
    class's matrices `t`, `r`: returns its index (k1: all done)."""
    for k in range(k0, k1):
        sender = senders[k]
        if sender >= len(slot_of) or slot_of[sender] < 0 or slot_of[sender] >= len(t):
            return k
        for i in range(bounds[k], bounds[k + 1]):
            if out[i] == DELIVERED:
                d = receivers[i]
                if d >= len(slot_of) or slot_of[d] < 0 or slot_of[d] >= len(t):
                    return k
        row_t, row_r = t[slot_of[sender]], r[slot_of[sender]]
        t_gen, code = t_gen_s[k], codes[k]
        for i in range(bounds[k], bounds[k + 1]):
            if out[i] == DELIVERED:
                _judge(out, i, slot_of[receivers[i]], row_t, row_r, t_gen, code)
    return k1


def decode_once(message: Message, decoder) -> bool:
    """Decode a message's payload the first time it is delivered; False if it is malformed."""
    if message.decoded is None and not message.decode_failed:
        try:
            message.decoded = decoder(message.payload)
        except ValueError:  # desim.messages.DecodeError
            message.decode_failed = True
    return not message.decode_failed


def filter_delivered(
    outcome: np.ndarray,
    message: Message,
    stale: StaleFilter,
    *,
    sender: int,
    receivers: np.ndarray,
    decoder=None,
) -> np.ndarray:
    """Turn delivered receptions into decode_error or stale where they are; returns the new outcomes.

    With a `decoder` the payload is decoded first (once per message); without, it is not decoded.
    """
    if decoder is None and not message.simulated:  # mark_stale returns `outcome` if none was delivered
        return stale.mark_stale(outcome, message.cls, sender, receivers, message.t_gen_s, message.resolution)
    delivered = outcome == DELIVERED
    if not delivered.any():
        return outcome
    if decoder is not None and not decode_once(message, decoder):
        outcome = outcome.copy()
        outcome[delivered] = DECODE_ERROR
        return outcome
    if not message.simulated:
        return stale.mark_stale(outcome, message.cls, sender, receivers, message.t_gen_s, message.resolution)
    outcome = outcome.copy()
    idx = np.flatnonzero(delivered)
    ok = stale.accept_keyed(message.simulated_for, receivers[idx], message.t_gen_s, message.resolution)
    outcome[idx[~ok]] = STALE
    return outcome


class DrawsAhead:
    """A latency model's draws from its stream taken n at a time, drawn DRAW_BLOCK ahead: the same values in
    the same order as a draw per call (a latency model's draws concatenate: radio_models.contract), at one
    numpy call per block instead of one per frame."""

    def __init__(self, model, rng: np.random.Generator):
        self.model, self.rng = model, rng
        self._drawn, self._at = np.zeros(0), 0

    def take(self, n: int) -> np.ndarray:
        if self._at + n > len(self._drawn):
            more = self.model.sample_s(max(DRAW_BLOCK, n), self.rng)
            self._drawn, self._at = np.concatenate((self._drawn[self._at :], more)), 0
        self._at += n
        return self._drawn[self._at - n : self._at]


def _nothing() -> None:
    pass


class Delivery:
    """Receptions the channel delivered -> accepted deliveries; put(Delivered) passes each one on."""

    def __init__(self, *, kernel, devices, codec, subscriptions, relay, host_latency, host_rng):
        """`relay` takes deliveries to RSUs, `subscriptions` those to vehicles; `host_latency` is the
        OBU -> host hop model (thesis Table 5: DSRC OBU - ROS) drawn from `host_rng`."""
        self.kernel, self.devices, self.codec = kernel, devices, codec
        self.subscriptions, self.relay = subscriptions, relay
        self.host_latency, self.host_rng = host_latency, host_rng
        self._host_draws = DrawsAhead(host_latency, host_rng)
        self.stale = StaleFilter()
        self.settle = _nothing
        """Called before the stale filter or the host draws are used: completes the frame ends deferred
        until then (desim.net.dsrc_reception.DsrcReception.complete)."""

    def accept(self, message: Message, outcome: np.ndarray, receivers: np.ndarray) -> np.ndarray:
        """Outcomes after decoding and the stale filter, for receiver device indices `receivers`."""
        self.settle()
        wanted = self.subscriptions.wants(message.cls)
        decoder = self.codec.decoder(message.cls, self.kernel.now) if wanted else None
        sender = self.devices.index[message.sender_id]
        return filter_delivered(
            outcome, message, self.stale, sender=sender, receivers=receivers, decoder=decoder
        )

    def accept_all(self, messages: list[Message], outcome: np.ndarray, receivers, n) -> np.ndarray:
        """`accept` of consecutive messages' receptions (n per message, in order), as one call per message
        gives them: in bulk (StaleFilter.mark_stale_all) when no part decodes them and none is simulated."""
        self.settle()
        if any(m.simulated or self.subscriptions.wants(m.cls) for m in messages):
            ends = np.cumsum(n).tolist()
            parts = [outcome[:0]]
            for m, start, end in zip(messages, [0, *ends[:-1]], ends, strict=True):
                parts.append(self.accept(m, outcome[start:end], receivers[start:end]))
            return np.concatenate(parts)
        index = self.devices.index
        senders = np.fromiter((index[m.sender_id] for m in messages), np.int64, len(messages))
        return self.stale.mark_stale_all(outcome, receivers, n, messages, senders)

    def host_latency_s(self, n: int) -> np.ndarray:
        """OBU -> host latency of n accepted receptions (the model's next n draws from host_rng)."""
        self.settle()
        return self._host_draws.take(n)

    def forget(self, device: int, t_s: float) -> None:
        """StaleFilter.forget, after the deferred frame ends."""
        self.settle()
        self.stale.forget(device, t_s)

    def wanted(self, cls: str) -> bool:
        """Whether a delivery of this class goes anywhere (an RSU relays, or a part subscribes)."""
        return self.relay.has_rsus or self.subscriptions.wants(cls)

    def put(self, item: Delivered) -> None:
        if self.devices.is_rsu[item.device]:
            self.relay.put(item)
        elif self.subscriptions.wants(item.message.cls):
            self.subscriptions.put(item)
