"""Property: any bytes decode to a message within its ranges or raise DecodeError, nothing else."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from desim.messages import (
    DecodeError,
    GeoReference,
    Superframe,
    bsm_fields,
    decode_bsm,
    decode_superframe,
    encode_bsm,
    encode_superframe,
)

GEO = GeoReference()
FUZZ = settings(max_examples=300, deadline=None)
# Independent oracle: SAE J2735 ranges (REFERENCE.md) of each flat BSM field.
BSM_RANGES = {
    "msgCnt": (0, 127),
    "id": (0, 2**32 - 1),
    "secMark": (0, 65535),
    "lat": (-900000000, 900000001),
    "long": (-1799999999, 1800000001),
    "elev": (-4096, 61439),
    "semiMajor": (0, 255),
    "semiMinor": (0, 255),
    "orientation": (0, 65535),
    "transmission": (0, 7),
    "speed": (0, 8191),
    "heading": (0, 28800),
    "angle": (-126, 127),
    "accelLong": (-2000, 2001),
    "accelLat": (-2000, 2001),
    "accelVert": (-127, 127),
    "accelYaw": (-32767, 32767),
    "wheelBrakes": (0, 31),
    "traction": (0, 3),
    "abs": (0, 3),
    "scs": (0, 3),
    "brakeBoost": (0, 2),
    "auxBrakes": (0, 3),
    "width": (0, 1023),
    "length": (0, 4095),
}
VALID_BSM = encode_bsm(
    bsm_fields(
        ["veh0"],
        x_m=[150.0],
        y_m=[-20.0],
        heading_rad=[0.4],
        speed_mps=[22.0],
        accel_mps2=[-1.2],
        length_m=[4.5],
        width_m=[1.8],
        t_s=61.234,
        msg_count=7,
        geo=GEO,
    ),
    0,
)
VALID_SUPERFRAME = encode_superframe(
    Superframe(
        sender_id=12345,
        t_s=3.5,
        ref_x_m=10.0,
        ref_y_m=20.0,
        ref_heading_rad=1.0,
        object_ids=[1, 2, 3],
        xy_m=[[15.0, 20.0], [0.0, 40.0], [-30.0, 5.0]],
        vel_mps=[[1.0, 0.0], [0.0, -3.0], [10.0, 10.0]],
        cov_m2=[np.eye(2) * 0.5, [[1.0, 0.3], [0.3, 2.0]], np.eye(2) * 4.0],
        vel_cov_m2ps2=[np.eye(2) * 0.2, [[0.5, 0.1], [0.1, 0.3]], np.eye(2)],
        pos_vel_cov_m2ps=[np.eye(2) * 0.1, [[0.2, 0.0], [0.05, 0.3]], np.zeros((2, 2))],
        age_s=[0.0, 0.1, 0.9],
        obj_type=[1, 2, 0],
    ),
    GEO,
)


@st.composite
def mutated(draw, valid: bytes) -> bytes:
    """A valid frame with bits flipped, truncated or extended."""
    data = bytearray(valid)
    for bit in draw(st.lists(st.integers(0, 8 * len(data) - 1), max_size=4)):
        data[bit // 8] ^= 0x80 >> (bit % 8)
    cut = draw(st.one_of(st.just(len(data)), st.integers(0, len(data) - 1)))
    return bytes(data[:cut]) + draw(st.binary(max_size=8))


def within(values: np.ndarray, lo: float, hi: float) -> bool:
    return bool(np.all((values >= lo) & (values <= hi)))


def check_bsm(data: bytes) -> None:
    try:
        message = decode_bsm(data, GEO, now_s=100.0)
    except DecodeError:
        return
    for name, (lo, hi) in BSM_RANGES.items():
        assert isinstance(message[name], int) and lo <= message[name] <= hi, name
    assert np.isnan(message["speed_mps"]) or 0.0 <= message["speed_mps"] <= 163.8
    assert np.isnan(message["heading_rad"]) or -np.pi < message["heading_rad"] <= np.pi
    assert np.isnan(message["t_s"]) or 40.0 < message["t_s"] <= 100.0


def check_superframe(data: bytes) -> None:
    try:
        sf = decode_superframe(data, GEO, now_s=100.0)
    except DecodeError:
        return
    k = len(sf.object_ids)
    assert k <= 255 and sf.xy_m.shape == (k, 2) and sf.cov_m2.shape == (k, 2, 2)
    assert within(sf.object_ids, 0, 65535) and within(sf.obj_type, 0, 3)
    assert np.isfinite(sf.xy_m).all() and np.all(np.abs(sf.vel_mps) <= 163.82)
    variances = np.diagonal(sf.cov_m2, axis1=1, axis2=2)
    assert within(variances, 0.0, 655.35)
    assert np.all(np.linalg.det(sf.cov_m2) >= -1e-9)
    assert within(sf.age_s, 0.0, 65.535)


@FUZZ
@given(st.binary(max_size=64))
def test_random_bytes_as_bsm(data):
    check_bsm(data)


@FUZZ
@given(mutated(VALID_BSM))
def test_mutated_bsm(data):
    check_bsm(data)


@FUZZ
@given(st.binary(max_size=96))
def test_random_bytes_as_superframe(data):
    check_superframe(data)


@FUZZ
@given(mutated(VALID_SUPERFRAME))
def test_mutated_superframe(data):
    check_superframe(data)


def test_the_unmutated_frames_decode():
    assert decode_bsm(VALID_BSM)["msgCnt"] == 7
    assert decode_superframe(VALID_SUPERFRAME, GEO).object_ids.tolist() == [1, 2, 3]
