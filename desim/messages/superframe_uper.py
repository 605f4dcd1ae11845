"""UPER bytes of a Superframe without asn1tools: its fixed bit layout, packed and read directly.

Every element of superframe_subset.asn's Superframe is a constrained integer, an enumeration or a
fixed-size OCTET STRING, so each takes a fixed number of bits (`value - lo` in ceil(log2(hi - lo + 1))
bits, X.691 11.6); the message is the extension bit (0), the header elements, the object count as a
constrained whole number (SIZE(0..255): 8 bits, X.691 20.6), each DetectedObject's elements in order
(no extension marker), padded to an octet. superframe_subset.asn stays the source of truth:
tests/unit/messages/test_superframe_uper.py compares these bytes with asn1tools' on thousands of random
superframes, and `unpack` gives up (None) on anything but a plain in-range message of the right
length, which the caller then decodes with asn1tools (its errors, its reading of extensions).
"""

from functools import cache

import numpy as np

from desim.messages import uper_bits

HEADER_LAYOUT: tuple[tuple[str, int, int], ...] = (
    ("id", 0, 2**32 - 1),  # TemporaryID: OCTET STRING (SIZE(4)), big-endian
    ("msgCnt", 0, 127),  # MsgCount
    ("secMark", 0, 65535),  # DSecond
    ("refLat", -900000000, 900000001),  # Latitude
    ("refLong", -1799999999, 1800000001),  # Longitude
    ("refHeading", 0, 28800),  # Heading
)
"""Superframe's elements before `objects`, in encoding order, with lo, hi."""
OBJECT_LAYOUT: tuple[tuple[str, int, int], ...] = (
    ("objectId", 0, 65535),
    ("objType", 0, 3),  # ObjectType: 4 root enumerations, no extension marker
    ("offsetX", -32767, 32767),
    ("offsetY", -32767, 32767),
    ("velX", -8191, 8191),
    ("velY", -8191, 8191),
    ("varX", 0, 65535),
    ("varY", 0, 65535),
    ("covXY", -32767, 32767),
    ("ageMs", 0, 65535),
    ("gainXX", -32767, 32767),
    ("gainXY", -32767, 32767),
    ("gainYX", -32767, 32767),
    ("gainYY", -32767, 32767),
    ("velVarX", 0, 65535),
    ("velVarY", 0, 65535),
    ("velCovXY", -32767, 32767),
)
"""DetectedObject's elements in encoding order, with lo, hi."""
MAX_OBJECTS = 255
COUNT_BITS = 8  # SEQUENCE (SIZE(0..255)) OF: the count as a constrained whole number


def _bits(lo: int, hi: int) -> int:
    return (hi - lo).bit_length()


_HEADER = tuple((name, lo, _bits(lo, hi)) for name, lo, hi in HEADER_LAYOUT)
_OBJECT = tuple((lo, _bits(lo, hi)) for _, lo, hi in OBJECT_LAYOUT)
HEADER_BITS = 1 + sum(bits for _, _, bits in _HEADER) + COUNT_BITS
"""Bits before the first object: the extension bit, the header elements, the object count."""
OBJECT_BITS = sum(bits for _, bits in _OBJECT)
_OBJECT_LO = np.array([lo for _, lo, _ in OBJECT_LAYOUT], np.int64)
_OBJECT_SPAN = np.array([hi - lo for _, lo, hi in OBJECT_LAYOUT], np.int64)
_WIDE = 16
"""Every object element fits 16 bits: an object is unpacked to 17 x 16 bits and the used ones selected."""
_SHIFTS = np.arange(_WIDE - 1, -1, -1, dtype=np.int64)
_USED = np.concatenate([i * _WIDE + np.arange(_WIDE - bits, _WIDE) for i, (_, bits) in enumerate(_OBJECT)])
"""Positions of an object's encoded bits among its elements' 16-bit big-endian spellings."""
_HEADER_OCTETS = -(-HEADER_BITS // 8)


def octets(n_objects: int) -> int:
    """Length of the encoding of a Superframe with n_objects objects."""
    return -(-(HEADER_BITS + n_objects * OBJECT_BITS) // 8)


_HEADER_LO = np.array([lo for _, lo, _ in _HEADER] + [0], np.int64)


@cache
def _widths(n_objects: int) -> np.ndarray:
    """Widths of the header elements, the count and n_objects objects' elements (read-only, per count)."""
    widths = np.array(
        [bits for _, _, bits in _HEADER] + [COUNT_BITS] + [bits for _, bits in _OBJECT] * n_objects
    )
    widths.flags.writeable = False
    return widths


def pack(header: dict[str, int], objects: np.ndarray) -> bytes:
    """The UPER bytes of a Superframe: `header` its elements before `objects` (the id as an int), `objects`
    (k, 17) int64 in OBJECT_LAYOUT order, each within its element's range (asn1tools' bytes), packed in
    one compiled pass (uper_bits.pack) after the extension bit."""
    k = len(objects)
    head = np.array([header[name] for name, _, _ in _HEADER] + [k], np.int64) - _HEADER_LO
    values = np.concatenate((head, (objects - _OBJECT_LO).ravel()))[None, :]
    return uper_bits.pack(values, _widths(k), 1, octets(k)).tobytes()


def unpack(data: bytes) -> tuple[dict[str, int], np.ndarray] | None:
    """(header, objects) as `pack` takes them, or None unless `data` is a Superframe with the extension
    bit 0, as many octets as its object count needs and every element within its range."""
    if len(data) < octets(0) or data[0] & 0x80:
        return None
    head = int.from_bytes(data[:_HEADER_OCTETS], "big") >> (-HEADER_BITS % 8)
    n_objects = head & (1 << COUNT_BITS) - 1
    if len(data) != octets(n_objects):
        return None
    head >>= COUNT_BITS
    header = {}
    for name, lo, bits in reversed(_HEADER):
        header[name] = (head & (1 << bits) - 1) + lo
        head >>= bits
    bits = np.unpackbits(np.frombuffer(data, np.uint8))[HEADER_BITS : HEADER_BITS + n_objects * OBJECT_BITS]
    wide = np.zeros((n_objects, len(OBJECT_LAYOUT) * _WIDE), np.int64)
    wide[:, _USED] = bits.reshape(n_objects, OBJECT_BITS)
    raw = wide.reshape(n_objects, len(OBJECT_LAYOUT), _WIDE) @ (1 << _SHIFTS)
    if (raw > _OBJECT_SPAN).any() or any(header[name] > hi for name, _, hi in HEADER_LAYOUT):
        return None
    return header, raw + _OBJECT_LO
