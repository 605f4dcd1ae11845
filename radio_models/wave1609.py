"""IEEE 1609.4 multi-channel operation: US channels, RSU EIRP limits, alternating CCH/SCH access.

Times are resolved to 1 ns, so a frame requested at 0.104 s is on the boundary, not 1e-17 s before it.
"""

import numpy as np

CCH = 178
"""Control channel [REFERENCE IEEE 1609.4]."""
CHANNELS = (172, 174, 176, 178, 180, 182, 184)
"""US DSRC channels; 172 is safety of life (47 CFR 90.377(b)) [REFERENCE IEEE 1609.4]."""
RSU_EIRP_LIMIT_DBM = {172: 33.0, 174: 33.0, 176: 33.0, 178: 33.0, 180: 23.0, 182: 23.0, 184: 33.0}
"""RSU EIRP limits per channel [47 CFR 90.377]."""
SYNC_INTERVAL_S = 0.100
CCH_INTERVAL_S = 0.050
SCH_INTERVAL_S = 0.050
GUARD_S = 0.004
"""Sync 100 ms = CCH 50 ms + SCH 50 ms, 4 ms guard at the start of each [ns-3 wave docs; Veins]."""
CHANNEL_KINDS = ("cch", "sch")
MODES = ("continuous", "alternating")
"""Access modes implemented (extended and immediate access are not)."""

_NS = 1e9
_SYNC_NS, _HALF_NS, _GUARD_NS = (round(v * _NS) for v in (SYNC_INTERVAL_S, CCH_INTERVAL_S, GUARD_S))


def channel_frequency_hz(channel: int) -> float:
    """Centre frequency 5 GHz + 5 MHz * channel (172: 5.860, 178: 5.890, 184: 5.920 GHz) [REFERENCE]."""
    if channel not in CHANNELS:
        raise ValueError(f"channel={channel!r} is not allowed; allowed: {', '.join(map(str, CHANNELS))}")
    return 5.0e9 + 5.0e6 * channel


def _ns(t_s) -> np.ndarray:
    return np.rint(np.asarray(t_s, dtype=float) * _NS).astype(np.int64)


def _check(channel_kind: str, mode: str) -> None:
    if channel_kind not in CHANNEL_KINDS:
        raise ValueError(f"channel_kind={channel_kind!r} is not allowed; allowed: {', '.join(CHANNEL_KINDS)}")
    if mode not in MODES:
        raise ValueError(f"mode={mode!r} is not allowed; allowed: {', '.join(MODES)}")


def _interval_start_ns(t_ns: np.ndarray, channel_kind: str) -> np.ndarray:
    """Start of the latest interval of that channel kind beginning at or before t."""
    offset = 0 if channel_kind == "cch" else _HALF_NS
    return (t_ns - offset) // _SYNC_NS * _SYNC_NS + offset


def interval_of(t_s):
    """(channel interval "cch"/"sch", in its guard) at each time [IEEE 1609.4]."""
    phase = _ns(t_s) % _SYNC_NS
    kind = np.where(phase < _HALF_NS, "cch", "sch")
    return kind[()], (phase % _HALF_NS < _GUARD_NS)[()]


def next_start_s(t_s, duration_s, channel_kind: str, mode: str):
    """Earliest start >= t_s outside a guard, ending strictly before its interval ends [1609.4; Veins]."""
    _check(channel_kind, mode)
    t, duration = np.broadcast_arrays(np.asarray(t_s, dtype=float), np.asarray(duration_s, dtype=float))
    if mode == "continuous":
        return t.copy()[()]
    t_ns, d_ns = _ns(t), _ns(duration)
    if np.any(d_ns >= _HALF_NS - _GUARD_NS) or np.any(d_ns < 0):
        raise ValueError(f"duration_s={duration_s!r} is not allowed; allowed: 0 <= duration < 46 ms")
    start = _interval_start_ns(t_ns, channel_kind)
    wait_ns = np.where(t_ns < start + _GUARD_NS, start + _GUARD_NS, start + _SYNC_NS + _GUARD_NS)
    # Veins Mac1609_4 sends only if timeLeftInSlot() > sendingDuration
    fits_now = (t_ns >= start + _GUARD_NS) & (t_ns + d_ns < start + _HALF_NS)
    return np.where(fits_now, t, wait_ns / _NS)[()]


def interval_end_s(t_s, channel_kind: str):
    """End of the latest interval of that channel kind beginning at or before t [IEEE 1609.4]."""
    _check(channel_kind, "alternating")
    return ((_interval_start_ns(_ns(t_s), channel_kind) + _HALF_NS) / _NS)[()]


def listening(t_start_s, t_end_s, channel_kind: str, mode: str):
    """Whether a device is tuned to that channel kind, past the guard, for the whole frame [IEEE 1609.4]."""
    _check(channel_kind, mode)
    start_ns, end_ns = np.broadcast_arrays(_ns(t_start_s), _ns(t_end_s))
    if mode == "continuous":
        return np.ones(start_ns.shape, dtype=bool)[()]
    start = _interval_start_ns(start_ns, channel_kind)
    return ((start_ns >= start + _GUARD_NS) & (end_ns <= start + _HALF_NS))[()]
