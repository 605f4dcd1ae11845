"""The array BSM encoder gives asn1tools' bytes (j2735_subset.asn is the source of truth)."""

import numpy as np

from desim.messages import GeoReference, bsm_fields, encode_bsm, encode_bsms
from desim.messages.bsm_uper import CORE_LAYOUT, FRAME_OCTETS
from tests.unit.messages.test_bsm import fields


def random_fields(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """n BSMs with every element uniform over its whole range, the first rows at the range's ends."""
    out = {}
    for name, lo, hi in CORE_LAYOUT:
        values = rng.integers(lo, hi, n, endpoint=True, dtype=np.int64)
        values[:2] = lo, hi
        out[name] = values
    return out


def test_random_messages_match_asn1tools_bytes():
    f = random_fields(5000, np.random.default_rng(13))
    got = encode_bsms(f)
    assert got == [encode_bsm(f, i) for i in range(5000)]
    assert {len(b) for b in got} == {FRAME_OCTETS}


def test_fields_of_vehicles_match_asn1tools_bytes():
    f = fields()
    assert encode_bsms(f) == [encode_bsm(f, i) for i in range(4)]


def test_layout_covers_every_field():
    f = bsm_fields(
        ["v"],
        x_m=[0.0],
        y_m=[0.0],
        heading_rad=[0.0],
        speed_mps=[1.0],
        accel_mps2=[0.0],
        length_m=[4.0],
        width_m=[2.0],
        t_s=0.0,
        msg_count=0,
        geo=GeoReference(),
    )
    assert sorted(f) == sorted(name for name, _, _ in CORE_LAYOUT)
