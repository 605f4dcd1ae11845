"""IEEE 802.11p EDCA MAC for OCB broadcast: timing, access categories, backoff, saturated success."""

from typing import NamedTuple

import numpy as np

SLOT_US = 13
"""Slot time [IEEE 802.11 OCB; Veins Mac1609_4]."""
SIFS_US = 32
"""SIFS [IEEE 802.11 OCB; Veins Mac1609_4]."""
VULNERABLE_US = 11
"""A frame that started less than this ago is not yet sensed by a station deciding to send:
aCCATime 8 + aRxTxTurnaroundTime 2 + aAirPropagationTime 1 us [IEEE 802.11-2016 Table 17-21, 10 MHz]."""
ACK_US = 88
"""An ACK at the base rate, 3 Mb/s in 10 MHz: 40 us preamble + SIGNAL, 6 symbols of 8 us (ns-3.37 WifiPhy)."""
EIFS_EXTRA_US = SIFS_US + ACK_US
"""EIFS - DIFS (EIFS - DIFS + AIFS[AC] for EDCA): waited in addition after a reception that failed
[IEEE 802.11-2016 10.3.2.3.7, 10.22.2.4; ns-3.37 ChannelAccessManager EifsNoDifs]."""
SLOT_S = SLOT_US / 1e6
SIFS_S = SIFS_US / 1e6


class Edca(NamedTuple):
    """EDCA parameters of one access category."""

    aifsn: int
    cw_min: int
    cw_max: int


EDCA = {
    "AC_VO": Edca(2, 3, 7),
    "AC_VI": Edca(3, 7, 15),
    "AC_BE": Edca(6, 15, 1023),
    "AC_BK": Edca(9, 15, 1023),
}
"""Per access category [IEEE 802.11 EDCA for OCB; Veins Mac1609_4]."""
DCF = Edca(2, 15, 1023)
"""Every frame alike without QoS: DIFS = SIFS + 2 slots, CW 15..1023 [ns-3.37 OcbWifiMac, non-QoS Txop]."""


def edca(ac: str) -> Edca:
    """EDCA parameters of an access category; an unknown one raises ValueError naming the allowed ones."""
    if ac not in EDCA:
        raise ValueError(f"access category {ac!r} is not allowed; allowed: {', '.join(EDCA)}")
    return EDCA[ac]


def aifs_s(ac: str) -> float:
    """AIFS = SIFS + AIFSN * slot [IEEE 802.11 EDCA]."""
    return (SIFS_US + edca(ac).aifsn * SLOT_US) / 1e6


def draw_backoff_slots(ac: str, rng: np.random.Generator, n: int | None = None):
    """Broadcast backoff: uniform integer in [0, CWmin], no doubling (no ACK, no retry) [IEEE 802.11 EDCA]."""
    return rng.integers(0, edca(ac).cw_min, size=n, endpoint=True)


def saturated_broadcast_success(n_stations, cw_min) -> np.ndarray:
    """P(no collision) = (1 - tau)^(n - 1), tau = 2 / (W + 1), W = CWmin + 1 [Bianchi without doubling]."""
    n = np.asarray(n_stations, dtype=float)
    w = np.asarray(cw_min, dtype=float) + 1.0
    if np.any(n < 1) or np.any(w < 1):
        allowed = "n_stations >= 1, cw_min >= 0"
        raise ValueError(f"n_stations={n_stations!r}, cw_min={cw_min!r} are not allowed; allowed: {allowed}")
    tau = 2.0 / (w + 1.0)
    return (1.0 - tau) ** (n - 1.0)
