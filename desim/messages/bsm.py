"""SAE J2735 BSM Part 1: BSMcoreData of all senders as integer arrays; UPER MessageFrame encode/decode."""

from functools import cache
from typing import NamedTuple

import numpy as np

from desim.messages.codec import SPEC, DecodeError, decode
from desim.messages.geo import GeoReference
from desim.messages.units import (
    LATITUDE,
    LONGITUDE,
    MSG_COUNT_MODULUS,
    heading_rad,
    heading_units,
    position_deg,
    quantise,
    restore,
    sec_mark_ms,
    send_time_s,
    temporary_id,
)

BASIC_SAFETY_MESSAGE_ID = 20  # J2735 DSRCmsgID basicSafetyMessage
SPEED_UNAVAILABLE = 8191  # J2735 DE_Speed (0.02 m/s)
ACCEL_UNAVAILABLE = 2001  # J2735 DE_Acceleration (0.01 m/s^2)
# J2735 codes for what desim does not model: DE_Elevation, PositionalAccuracy (DE_SemiMajorAxisAccuracy,
# DE_SemiMinorAxisAccuracy, DE_SemiMajorAxisOrientation), DE_TransmissionState, DE_SteeringWheelAngle,
# DE_VerticalAcceleration "unavailable"; DE_YawRate has no such code (0); DE_BrakeAppliedStatus bit 0 and
# the brake-system enumerations' value 0 are "unavailable".
UNMODELLED = {
    "elev": -4096,
    "semiMajor": 255,
    "semiMinor": 255,
    "orientation": 65535,
    "transmission": 7,
    "angle": 127,
    "accelLat": ACCEL_UNAVAILABLE,
    "accelVert": -127,
    "accelYaw": 0,
    "wheelBrakes": 0b10000,
    "traction": 0,
    "abs": 0,
    "scs": 0,
    "brakeBoost": 0,
    "auxBrakes": 0,
}
# BSMcoreData members that are SEQUENCEs: {member: {its member: flat field name}}.
_GROUPS = {
    "accuracy": {"semiMajor": "semiMajor", "semiMinor": "semiMinor", "orientation": "orientation"},
    "accelSet": {"long": "accelLong", "lat": "accelLat", "vert": "accelVert", "yaw": "accelYaw"},
    "brakes": {name: name for name in ("wheelBrakes", "traction", "abs", "scs", "brakeBoost", "auxBrakes")},
    "size": {"width": "width", "length": "length"},
}
_TOP = ("msgCnt", "id", "secMark", "lat", "long", "elev", "transmission", "speed", "heading", "angle")
# Scaled elements quantised together, in `bsm_fields`' stacking order, with their (unit, lo, hi, unavailable):
# J2735 DE_Latitude, DE_Longitude, DE_Speed (0.02 m/s), DE_Acceleration (0.01 m/s^2), DE_VehicleWidth and
# DE_VehicleLength (cm; 0 = unavailable).
_SCALED_NAMES = ("lat", "long", "speed", "accelLong", "width", "length")
_SCALED = tuple(  # unit (float), lo, hi, unavailable (int64), each a 6 x 1 column broadcast over the senders
    np.array(parameter)[:, None]
    for parameter in zip(
        LATITUDE,
        LONGITUDE,
        (0.02, 0, SPEED_UNAVAILABLE - 1, SPEED_UNAVAILABLE),
        (0.01, -2000, 2000, ACCEL_UNAVAILABLE),
        (0.01, 0, 1023, 0),
        (0.01, 0, 4095, 0),
        strict=True,
    )
)


def bsm_fields(
    ids, *, x_m, y_m, heading_rad, speed_mps, accel_mps2, length_m, width_m, t_s, msg_count, geo: GeoReference
) -> dict[str, np.ndarray]:
    """BSMcoreData of n senders at once, as int64 arrays in J2735 units, keyed by flat field name.

    `ids` are vehicle id strings (the 4-octet TemporaryID is their blake2b digest); `t_s` and
    `msg_count` are scalars or per-sender arrays (the count is taken modulo 128). NaN inputs
    become J2735's "unavailable" codes; everything else is clipped to the element's range.
    """
    n = len(ids)
    lat_deg, lon_deg = geo.to_lat_lon(x_m, y_m)
    scaled = quantise(np.array([lat_deg, lon_deg, speed_mps, accel_mps2, width_m, length_m], float), *_SCALED)
    fields = dict(zip(_SCALED_NAMES, scaled, strict=True))
    fields["msgCnt"] = np.zeros(n, dtype=np.int64) + np.mod(msg_count, MSG_COUNT_MODULUS)
    fields["id"] = np.fromiter((temporary_id(v) for v in ids), dtype=np.int64, count=n)
    fields["secMark"] = np.zeros(n, dtype=np.int64) + sec_mark_ms(t_s)
    fields["heading"] = heading_units(heading_rad)
    fields.update(_unmodelled(n))
    return fields


@cache
def _unmodelled(n: int) -> dict[str, np.ndarray]:
    """The constant fields of n senders (read-only arrays, shared: a BSM instant has few senders)."""
    fields = {name: np.full(n, code, dtype=np.int64) for name, code in UNMODELLED.items()}
    for array in fields.values():
        array.setflags(write=False)
    return fields


def encode_bsm(fields: dict[str, np.ndarray], i: int) -> bytes:
    """UPER J2735 MessageFrame carrying a core-only BasicSafetyMessage for sender `i` of `fields`."""
    core = {name: int(fields[name][i]) for name in _TOP}
    core["id"] = core["id"].to_bytes(4, "big")
    for group, members in _GROUPS.items():
        core[group] = {member: int(fields[flat][i]) for member, flat in members.items()}
    core["brakes"]["wheelBrakes"] = (bytes([core["brakes"]["wheelBrakes"] << 3]), 5)
    # every value is a Python int clipped to its element's range above: asn1tools' type checks are moot
    value = SPEC.encode("BasicSafetyMessage", {"coreData": core}, check_types=False)
    frame = {"messageId": BASIC_SAFETY_MESSAGE_ID, "value": value}
    return SPEC.encode("MessageFrame", frame, check_types=False)


def decode_bsm(data: bytes, geo: GeoReference | None = None, now_s: float | None = None) -> dict:
    """A received MessageFrame -> BSMcoreData (the same flat J2735 integers as `bsm_fields`) plus SI values.

    SI keys: lat_deg, lon_deg, x_m and y_m (with `geo`), speed_mps, heading_rad, accel_mps2,
    length_m, width_m, and t_s: the send time (the latest time <= `now_s` with this secMark),
    or seconds within the minute without `now_s`. Unavailable values are NaN. Part II and
    regional extensions are accepted and ignored. Anything malformed raises DecodeError.
    """
    frame = decode("MessageFrame", data)
    if frame["messageId"] != BASIC_SAFETY_MESSAGE_ID:
        raise DecodeError("not_bsm", f"messageId {frame['messageId']}")
    core = decode("BasicSafetyMessage", frame["value"])["coreData"]
    fields = {name: core[name] for name in _TOP}
    fields["id"] = int.from_bytes(core["id"], "big")
    for group, members in _GROUPS.items():
        fields.update({flat: core[group][member] for member, flat in members.items()})
    fields["wheelBrakes"] = fields["wheelBrakes"][0][0] >> 3
    return fields | _si_values(fields, geo, now_s)


def _si_values(fields: dict, geo: GeoReference | None, now_s: float | None) -> dict[str, float]:
    """SI values of decoded BSMcoreData; see `decode_bsm`."""
    lat_deg, lon_deg = position_deg(fields["lat"], fields["long"])
    si = {
        "lat_deg": lat_deg,
        "lon_deg": lon_deg,
        "speed_mps": restore(fields["speed"], 0.02, SPEED_UNAVAILABLE),
        "heading_rad": heading_rad(fields["heading"]),
        "accel_mps2": restore(fields["accelLong"], 0.01, ACCEL_UNAVAILABLE),
        "length_m": restore(fields["length"], 0.01),
        "width_m": restore(fields["width"], 0.01),
        "t_s": send_time_s(fields["secMark"], now_s),
    }
    if geo is not None:
        si["x_m"], si["y_m"] = geo.to_xy(lat_deg, lon_deg)
    return {key: float(value) for key, value in si.items()}


class HeardBsm(NamedTuple):
    """What a receiver keeps of a decoded BSM (decode_bsm with a GeoReference) to place its sender."""

    t_s: float
    x_m: float
    y_m: float
    speed_mps: float
    heading_rad: float
    length_m: float
    width_m: float


def heard(decoded: dict) -> HeardBsm:
    """The HeardBsm of a decoded BSM."""
    return HeardBsm(*(decoded[k] for k in HeardBsm._fields))
