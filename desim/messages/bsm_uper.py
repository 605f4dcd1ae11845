"""UPER MessageFrame bytes of core-only BSMs without asn1tools: the fixed bit layout, packed directly.

A core-only BasicSafetyMessage has a fixed layout in UPER (X.691): every BSMcoreData element is a
constrained integer, an enumeration, a fixed-size BIT or OCTET STRING, so each takes a fixed number
of bits (`value - lo` in ceil(log2(hi - lo + 1)) bits, X.691 11.6). The message is: extension bit 0,
partII and regional absent (2 bits), the core elements in order, padded to an octet; the MessageFrame
is: extension bit 0, messageId (15 bits), the value's length in one octet, the value's octets.
j2735_subset.asn stays the source of truth: tests/unit/messages/test_bsm_uper.py compares these bytes
with asn1tools' (desim.messages.bsm.encode_bsm) on thousands of random messages.
"""

import numpy as np

from desim.messages import uper_bits

CORE_LAYOUT: tuple[tuple[str, int, int], ...] = (
    ("msgCnt", 0, 127),  # MsgCount
    ("id", 0, 2**32 - 1),  # TemporaryID: OCTET STRING (SIZE(4)), big-endian
    ("secMark", 0, 65535),  # DSecond
    ("lat", -900000000, 900000001),  # Latitude
    ("long", -1799999999, 1800000001),  # Longitude
    ("elev", -4096, 61439),  # Elevation
    ("semiMajor", 0, 255),  # PositionalAccuracy
    ("semiMinor", 0, 255),
    ("orientation", 0, 65535),
    ("transmission", 0, 7),  # TransmissionState: 8 root enumerations
    ("speed", 0, 8191),  # Speed
    ("heading", 0, 28800),  # Heading
    ("angle", -126, 127),  # SteeringWheelAngle
    ("accelLong", -2000, 2001),  # AccelerationSet4Way
    ("accelLat", -2000, 2001),
    ("accelVert", -127, 127),
    ("accelYaw", -32767, 32767),
    ("wheelBrakes", 0, 31),  # BrakeAppliedStatus: BIT STRING (SIZE(5)), bit 0 first
    ("traction", 0, 3),  # BrakeSystemStatus enumerations
    ("abs", 0, 3),
    ("scs", 0, 3),
    ("brakeBoost", 0, 2),
    ("auxBrakes", 0, 3),
    ("width", 0, 1023),  # VehicleSize
    ("length", 0, 4095),
)
"""BSMcoreData's elements in encoding order (flat names of desim.messages.bsm.bsm_fields), lo, hi."""
BASIC_SAFETY_MESSAGE_ID = 20  # J2735 DSRCmsgID basicSafetyMessage
MESSAGE_ID_BITS = 15  # DSRCmsgID ::= INTEGER (0..32767)


def _bits(lo: int, hi: int) -> int:
    return (hi - lo).bit_length()


_FIELDS = tuple((name, lo, _bits(lo, hi)) for name, lo, hi in CORE_LAYOUT)
CORE_BITS = 3 + sum(bits for _, _, bits in _FIELDS)
"""Bits of a core-only BasicSafetyMessage before padding (extension bit, two presence bits, core)."""
VALUE_OCTETS = -(-CORE_BITS // 8)
FRAME_OCTETS = (1 + MESSAGE_ID_BITS + 8) // 8 + VALUE_OCTETS
"""Octets of the MessageFrame of a core-only BSM (every one has this size)."""


_LAYOUT_LO = np.array([0, 0, 0] + [lo for _, lo, _ in _FIELDS], np.int64)
_WIDTHS = np.array([MESSAGE_ID_BITS, 8, 3] + [bits for _, _, bits in _FIELDS], np.int64)
"""After the MessageFrame's extension bit (0): messageId, the value's length determinant (< 128: one
octet), the value's extension and two presence bits (0), the core elements."""
_WIDTHS.flags.writeable = False  # read-only as superframe_uper's: one compiled signature of uper_bits.pack


def encode_bsms(fields: dict[str, np.ndarray]) -> list[bytes]:
    """MessageFrame bytes of every sender of `fields` (bsm_fields: int64 arrays in J2735 units, each
    within its element's range), the same bytes as encode_bsm(fields, i) for each i, packed for all
    senders in one compiled pass (uper_bits.pack; a BSM plan has every sender: ~0.3 us a message,
    Python's integers ~2.2)."""
    n = len(fields["msgCnt"])
    frame = [np.full(n, BASIC_SAFETY_MESSAGE_ID), np.full(n, VALUE_OCTETS), np.zeros(n, np.int64)]
    values = np.column_stack([*frame, *(np.asarray(fields[name], np.int64) for name, _, _ in _FIELDS)])
    data = uper_bits.pack(values - _LAYOUT_LO, _WIDTHS, 1, FRAME_OCTETS).tobytes()
    return [data[i : i + FRAME_OCTETS] for i in range(0, len(data), FRAME_OCTETS)]
