"""Messages: SAE J2735 BSM Part 1 and the payload superframe as real UPER encodings, and WAVE frame sizes."""

from desim.messages.bsm import HeardBsm, bsm_fields, decode_bsm, encode_bsm, heard
from desim.messages.bsm_uper import encode_bsms
from desim.messages.codec import DecodeError
from desim.messages.framing import PSID_BSM, PSID_SUPERFRAME, frame_bytes, frame_layers
from desim.messages.geo import GeoReference
from desim.messages.superframe import (
    ObjectType,
    Superframe,
    decode_superframe,
    encode_superframe,
    low_resolution,
)
from desim.messages.units import temporary_id

__all__ = [
    "PSID_BSM",
    "PSID_SUPERFRAME",
    "DecodeError",
    "GeoReference",
    "HeardBsm",
    "ObjectType",
    "Superframe",
    "bsm_fields",
    "decode_bsm",
    "decode_superframe",
    "encode_bsm",
    "encode_bsms",
    "encode_superframe",
    "frame_bytes",
    "frame_layers",
    "heard",
    "low_resolution",
    "temporary_id",
]
