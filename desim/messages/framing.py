"""On-air size of a WAVE short message: the MPDU (802.11 MAC header + body + FCS), which airtime uses.

Layers, inside out: the encoded payload; its IEEE 1609.2 security wrapper; the WSMP header;
the LLC header; the 802.11 QoS-data MAC header and FCS around that body.
"""

from functools import cache

import numpy as np

PSID_BSM = 0x20  # IEEE RA PSID listing (IEEE 1609.12): vehicle-to-vehicle safety and awareness, SAE J2735
# Project-chosen PSID for superframes (no standard allocation): one of the 1-octet values the IEEE RA
# PSID listing marks "reserved for private use" (0x1D..0x1E, ISO 15628).
PSID_SUPERFRAME = 0x1E
SECURITY_MODES = ("none", "digest", "certificate")
DIGEST_BYTES = (
    93  # IEEE 1609.2 signed SPDU with a certificate digest, measured from captured SPDUs (REFERENCE.md)
)
CERTIFICATE_BYTES = 160  # (unverified) IEEE 1609.2 signed SPDU carrying the full certificate (REFERENCE.md)
LLC_BYTES = {
    "ethertype": 2,
    "snap": 8,
}  # IEEE 1609.3: EtherType 0x88DC (EPD) or LLC/SNAP AA-AA-03-000000 + it
MAC_HEADER_BYTES = (
    26  # 802.11 QoS data: frame control 2, duration 2, 3 addresses 18, sequence 2, QoS control 2
)
FCS_BYTES = 4  # 802.11 frame check sequence (CRC-32)


def psid_bytes(psid: int) -> int:
    """Length of a p-encoded PSID (IEEE 1609.12 §4.2): 1 octet below 0x80, up to 4 octets."""
    for octets, limit in enumerate((0x80, 0x4080, 0x204080, 0x10204080), start=1):
        if 0 <= psid < limit:
            return octets
    raise ValueError(f"PSID must be within 0..0x1020407F, got {psid:#x}")


def frame_layers(
    payload_bytes,
    security: str = "digest",
    certificate_bytes: int = CERTIFICATE_BYTES,
    digest_bytes: int = DIGEST_BYTES,
    llc: str = "ethertype",
    psid: int = PSID_BSM,
) -> dict[str, np.ndarray]:
    """Bytes of each layer of the MPDU around encoded payloads (vectorised), and their sum "mpdu".

    WSMP v3 header without extension fields (IEEE 1609.3-2016 §8.3): subtype 4 bits + option
    indicator 1 bit + version 3 bits = 1 B, TPID 1 B, p-encoded PSID 1..4 B, WSM length 1 B
    for WSM data (payload + security) below 128 B, else 2 B; 4 B for an unsigned BSM, 5 B signed.
    """
    if security not in SECURITY_MODES:
        raise ValueError(f"security must be one of {SECURITY_MODES}, got {security!r}")
    if llc not in LLC_BYTES:
        raise ValueError(f"llc must be one of {tuple(LLC_BYTES)}, got {llc!r}")
    payload = np.asarray(payload_bytes, dtype=np.int64)
    security_bytes = {"none": 0, "digest": digest_bytes, "certificate": certificate_bytes}[security]
    wsm_data = payload + security_bytes
    layers = {
        "payload": payload,
        "security": np.full_like(payload, security_bytes),
        "wsmp": 2 + psid_bytes(psid) + np.where(wsm_data < 128, 1, 2),
        "llc": np.full_like(payload, LLC_BYTES[llc]),
        "mac_header": np.full_like(payload, MAC_HEADER_BYTES),
        "fcs": np.full_like(payload, FCS_BYTES),
    }
    layers["mpdu"] = sum(layers.values())
    return layers


def frame_bytes(payload_bytes, **options):
    """MPDU bytes for encoded payload sizes (int for a scalar, else an array); `options` and the layers
    as in `frame_layers`."""
    if type(payload_bytes) is int:  # one frame: the few sizes of a run are computed once
        return _frame_bytes_of(payload_bytes, *sorted(options.items()))
    mpdu_bytes = frame_layers(payload_bytes, **options)["mpdu"]
    return int(mpdu_bytes) if mpdu_bytes.ndim == 0 else mpdu_bytes


@cache
def _frame_bytes_of(payload_bytes: int, *options: tuple[str, object]) -> int:
    """`frame_bytes` of one payload size."""
    return int(frame_layers(payload_bytes, **dict(options))["mpdu"])
