"""SAE J2735 data elements shared by the BSM and the superframe: SI arrays <-> scaled integers."""

import hashlib
from functools import cache

import numpy as np

from desim.geometry import heading_from_sumo_angle

POSITION_UNIT_DEG = 1e-7  # J2735 DE_Latitude, DE_Longitude: 1/10 micro degree
LAT_UNAVAILABLE = 900000001  # J2735 DE_Latitude (1/10 micro degree)
LON_UNAVAILABLE = 1800000001  # J2735 DE_Longitude (1/10 micro degree)
HEADING_UNAVAILABLE = 28800  # J2735 DE_Heading (0.0125 deg)
HEADING_UNIT_DEG = 0.0125  # J2735 DE_Heading
MINUTE_MS = 60000  # J2735 DE_DSecond: ms within the minute; 60000..60999 leap second, 65535 unavailable
SEC_MARK_S = 1e-3
"""Resolution of a J2735 DSecond (secMark): message times travel rounded to the millisecond."""
MSG_COUNT_MODULUS = 128  # J2735 DE_MsgCount 0..127


def quantise(values, unit: float, lo: int, hi: int, unavailable: int | None, rounding=np.rint) -> np.ndarray:
    """SI values -> integer multiples of `unit` clipped to [lo, hi]; NaN -> `unavailable` (None: error).

    `unit`, `lo`, `hi` and `unavailable` may be arrays that broadcast against `values` (one element per
    row of a stack of fields: one call instead of one per field).
    """
    scaled = np.asarray(values, dtype=float) / unit
    missing = np.isnan(scaled)
    if not missing.any():  # the usual case, without the NaN handling (np.minimum/maximum: np.clip is slower)
        return np.minimum(np.maximum(rounding(scaled), lo), hi).astype(np.int64)
    if unavailable is None:
        raise ValueError("NaN in a field that has no 'unavailable' code")
    units = np.minimum(np.maximum(rounding(np.where(missing, 0.0, scaled)), lo), hi).astype(np.int64)
    return np.where(missing, unavailable, units)


def restore(units, unit: float, unavailable: int | None = None) -> np.ndarray:
    """Integer units -> SI floats; the `unavailable` code -> NaN."""
    units = np.asarray(units)
    values = units * unit
    return values if unavailable is None else np.where(units == unavailable, np.nan, values)


# (unit, lo, hi, unavailable) of J2735 DE_Latitude and DE_Longitude, as `quantise` takes them
LATITUDE = (POSITION_UNIT_DEG, -900000000, 900000000, LAT_UNAVAILABLE)
LONGITUDE = (POSITION_UNIT_DEG, -1799999999, 1800000000, LON_UNAVAILABLE)


def position_units(lat_deg, lon_deg) -> tuple[np.ndarray, np.ndarray]:
    """Degrees -> J2735 Latitude, Longitude (1/10 micro degree; NaN -> unavailable)."""
    return quantise(lat_deg, *LATITUDE), quantise(lon_deg, *LONGITUDE)


def position_deg(lat_units, lon_units) -> tuple[np.ndarray, np.ndarray]:
    """J2735 Latitude, Longitude -> degrees (NaN where unavailable)."""
    return (
        restore(lat_units, POSITION_UNIT_DEG, LAT_UNAVAILABLE),
        restore(lon_units, POSITION_UNIT_DEG, LON_UNAVAILABLE),
    )


def heading_units(heading_rad) -> np.ndarray:
    """desim heading (rad, counter-clockwise from east) -> J2735 Heading (0.0125 deg clockwise from north)."""
    clockwise_from_north_deg = 90.0 - np.degrees(np.asarray(heading_rad, dtype=float))
    units = np.mod(np.rint(clockwise_from_north_deg / HEADING_UNIT_DEG), HEADING_UNAVAILABLE)
    return np.where(np.isnan(units), HEADING_UNAVAILABLE, units).astype(np.int64)


def heading_rad(units) -> np.ndarray:
    """J2735 Heading -> desim heading (rad, counter-clockwise from east, in (-pi, pi]; NaN if unavailable)."""
    return heading_from_sumo_angle(restore(units, HEADING_UNIT_DEG, HEADING_UNAVAILABLE))


def sec_mark_ms(t_s) -> np.ndarray:
    """Simulation time -> J2735 DSecond: milliseconds within the minute (0..59999), rounded to the ms."""
    return np.mod(np.rint(np.asarray(t_s, dtype=float) * 1000.0), MINUTE_MS).astype(np.int64)


def send_time_s(sec_mark, now_s: float | None = None) -> np.ndarray:
    """DSecond -> the latest time <= `now_s` with it, or seconds within the minute (NaN: leap/unavailable)."""
    sec_mark = np.asarray(sec_mark)
    if now_s is None:
        sent_ms = sec_mark
    else:
        now_ms = np.rint(now_s * 1000.0)
        sent_ms = now_ms - np.mod(now_ms - sec_mark, MINUTE_MS)
    return np.where(sec_mark < MINUTE_MS, sent_ms / 1000.0, np.nan)


@cache
def temporary_id(vehicle_id: str) -> int:
    """J2735 TemporaryID (4 octets as a big-endian int) of a vehicle id: its blake2b digest, stable."""
    return int.from_bytes(hashlib.blake2b(vehicle_id.encode(), digest_size=4).digest(), "big")
