"""The rows of the `messages` and `latency` tables, built for a block of records at once.

The recording tap (desim.net.tap) hands over the records of a few thousand transmissions at a time; each
column is then one concatenation or np.repeat over the block instead of one recorder call per record,
and strings are codes into one vocabulary (the recorder's Coded: one Arrow take per flush). The columns
are those the tap wrote one record at a time before (the same values, nulls and NaNs): a transmission
row (event "tx") has nulls where only a reception has a value, a reception that was not delivered has
NaN arrival and latency.
"""

import numpy as np
import pyarrow as pa

from desim.net.batches import Hops, Receptions, Transmitted
from desim.net.frames import DELIVERED, OUTCOMES
from desim.recorder import Coded

_ONE_NAN = np.full(1, np.nan)
_NULL_ON_TX = ("t_arrival_s", "distance_m", "rx_power_dbm", "sinr_db", "latency_s")
"""`messages` columns that are null on a transmission row."""


class Vocabulary:
    """Strings as integer codes into an append-only list (what the recorder's Coded takes)."""

    def __init__(self):
        self.values: list[str] = []
        self._code: dict[str, int] = {}
        self._device_codes = np.zeros(0, np.int64)
        """Code of each device index's id (-1: not looked up yet)."""
        self.outcome_codes = self.codes(OUTCOMES)
        """Code of each outcome code (desim.net.frames.OUTCOMES)."""

    def code(self, value: str) -> int:
        code = self._code.get(value)
        if code is None:
            code = self._code[value] = len(self.values)
            self.values.append(value)
        return code

    def codes(self, values) -> np.ndarray:
        return np.fromiter((self.code(v) for v in values), np.int64, len(values))

    def receivers(self, receivers) -> np.ndarray:
        """Codes of a record's receivers: ids, or Coded device indices into DeviceTable.ids."""
        if type(receivers) is not Coded:
            return self.codes(receivers)
        devices, ids = receivers.codes, receivers.values
        if len(devices) and devices.max() >= len(self._device_codes):
            grown = np.full(len(ids), -1, np.int64)
            grown[: len(self._device_codes)] = self._device_codes
            self._device_codes = grown
        codes = self._device_codes[devices]
        for i in np.flatnonzero(codes < 0).tolist():
            codes[i] = self._device_codes[devices[i]] = self.code(ids[devices[i]])
        return codes

    def column(self, codes: np.ndarray) -> Coded:
        return Coded(codes, self.values)


def message_rows(records: list[Transmitted | Receptions], vocab: Vocabulary) -> dict[str, object]:
    """`messages` columns of the records, in order: one row per Transmitted, one per receiver of a
    Receptions (records with no receivers give none)."""
    n, is_tx, msg_id, t_gen_s, simulated, strings = [], [], [], [], [], []
    channel, t_start_s, payload, frame, receiver, outcome = [], [], [], [], [], []
    arrival, distance, power, sinr, latency = [], [], [], [], []
    empty = vocab.code("")
    for r in records:
        m = r.message
        tx = type(r) is Transmitted
        k = 1 if tx else len(r.receivers)
        n.append(k)
        is_tx.append(tx)
        msg_id.append(m.msg_id)
        t_gen_s.append(m.t_gen_s)
        simulated.append(m.simulated)
        strings.append((m.cls, r.path, m.sender_id, m.resolution, r.relay))
        channel.append(r.channel)
        t_start_s.append(r.t_start_s)
        payload.append(r.payload_bytes)
        frame.append(r.frame_bytes)
        if tx:
            receiver.append(np.full(1, empty))
            outcome.append(np.full(1, vocab.code(r.outcome)))
            for column in (arrival, distance, power, sinr, latency):
                column.append(_ONE_NAN)
            continue
        delivered = r.outcome == DELIVERED
        receiver.append(vocab.receivers(r.receivers))
        outcome.append(vocab.outcome_codes[r.outcome])
        arrival.append(np.where(delivered, r.arrival_s, np.nan))
        latency.append(np.where(delivered, r.arrival_s - m.t_gen_s, np.nan))
        for column, values in ((distance, r.distance_m), (power, r.rx_power_dbm), (sinr, r.sinr_db)):
            column.append(np.full(k, np.nan) if values is None else values)
    n = np.array(n, np.int64)
    null = np.repeat(np.array(is_tx, bool), n)
    columns = zip(*strings, strict=True) if records else [()] * 5
    cls, path, sender, resolution, relay = (np.repeat(vocab.codes(column), n) for column in columns)
    events = np.where(null, vocab.code("tx"), vocab.code("rx"))
    return {
        "msg_id": np.repeat(np.array(msg_id, np.int64), n),
        "cls": vocab.column(cls),
        "path": vocab.column(path),
        "channel": np.repeat(np.array(channel, np.int16), n),
        "event": vocab.column(events),
        "sender": vocab.column(sender),
        "receiver": vocab.column(np.concatenate(receiver or [np.zeros(0, np.int64)])),
        "resolution": vocab.column(resolution),
        "t_gen_s": np.repeat(np.array(t_gen_s, float), n),
        "t_start_s": np.repeat(np.array(t_start_s, float), n),
        "payload_bytes": np.repeat(np.array(payload, np.int32), n),
        "frame_bytes": np.repeat(np.array(frame, np.int32), n),
        "outcome": vocab.column(np.concatenate(outcome or [np.zeros(0, np.int64)])),
        "relay": vocab.column(relay),
        "simulated": np.repeat(np.array(simulated, bool), n),
    } | {
        name: nullable(np.concatenate(parts or [np.zeros(0)]), null)
        for name, parts in zip(_NULL_ON_TX, (arrival, distance, power, sinr, latency), strict=True)
    }


def nullable(values: np.ndarray, null: np.ndarray) -> pa.Array:
    """A float64 Arrow array of `values`, null where `null` (its validity bitmap packed directly:
    pa.array(values, mask=null) takes ~0.3 us a value, this ~1 ns)."""
    validity = pa.py_buffer(np.packbits(~null, bitorder="little"))
    return pa.Array.from_buffers(pa.float64(), len(values), [validity, pa.py_buffer(values)])


def latency_rows(records: list[Hops], vocab: Vocabulary) -> dict[str, object]:
    """`latency` columns of the records, in order: per record, per hop, one row per receiver (or one
    row for a hop given as one value)."""
    n, msg_id, path, hop, receiver, latency = [], [], [], [], [], []
    for h in records:
        per_receiver = not isinstance(h.receiver, str)
        codes = vocab.receivers(h.receiver) if per_receiver else np.full(1, vocab.code(h.receiver))
        for name, latency_s in h.hops.items():
            values = np.array(latency_s, dtype=float, ndmin=1)
            n.append(len(values))
            msg_id.append(h.message.msg_id)
            path.append(vocab.code(h.path))
            hop.append(vocab.code(name))
            receiver.append(codes if len(codes) == len(values) else np.repeat(codes, len(values)))
            latency.append(values)
    n = np.array(n, np.int64)
    return {
        "msg_id": np.repeat(np.array(msg_id, np.int64), n),
        "path": vocab.column(np.repeat(np.array(path, np.int64), n)),
        "receiver": vocab.column(np.concatenate(receiver or [np.zeros(0, np.int64)])),
        "hop": vocab.column(np.repeat(np.array(hop, np.int64), n)),
        "latency_s": np.concatenate(latency or [np.zeros(0)]),
    }
