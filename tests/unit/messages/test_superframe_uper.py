"""The direct Superframe packer gives asn1tools' bytes, and its reader asn1tools' values or gives up
(superframe_subset.asn is the source of truth)."""

import numpy as np

from desim.messages.codec import SPEC
from desim.messages.superframe_uper import HEADER_LAYOUT, OBJECT_LAYOUT, octets, pack, unpack

NAMES = [name for name, _, _ in OBJECT_LAYOUT]


def random_superframe(rng: np.random.Generator) -> tuple[dict[str, int], np.ndarray]:
    """A header and 0-255 objects, every element uniform over its whole range (ends included often)."""
    header = {
        name: int(rng.choice([lo, hi, rng.integers(lo, hi, endpoint=True)])) for name, lo, hi in HEADER_LAYOUT
    }
    k = int(rng.choice([0, 1, 2, 20, rng.integers(0, 255, endpoint=True)]))
    objects = np.column_stack(
        [rng.integers(lo, hi, k, endpoint=True, dtype=np.int64) for _, lo, hi in OBJECT_LAYOUT]
    ).reshape(k, len(OBJECT_LAYOUT))
    if k:
        objects[0] = [lo for _, lo, _ in OBJECT_LAYOUT]
        objects[-1] = [hi for _, _, hi in OBJECT_LAYOUT]
    return header, objects


def asn1tools_value(header: dict[str, int], objects: np.ndarray) -> dict:
    return {
        **header,
        "id": header["id"].to_bytes(4, "big"),
        "objects": [dict(zip(NAMES, row, strict=True)) for row in objects.tolist()],
    }


def test_random_superframes_match_asn1tools_bytes_and_values():
    rng = np.random.default_rng(7)
    for _ in range(3000):
        header, objects = random_superframe(rng)
        data = pack(header, objects)
        assert data == SPEC.encode("Superframe", asn1tools_value(header, objects))
        assert len(data) == octets(len(objects))
        got_header, got_objects = unpack(data)
        assert got_header == header and np.array_equal(got_objects, objects)


def test_reader_agrees_with_asn1tools_or_gives_up_on_damaged_bytes():
    """Flipped bits, cut or lengthened messages: where the reader answers, asn1tools decodes the same values;
    where asn1tools rejects the bytes, the reader gives up (the caller then raises asn1tools' error)."""
    rng = np.random.default_rng(8)
    answered = given_up = 0
    for _ in range(3000):
        data = bytearray(pack(*random_superframe(rng)))
        damage = rng.integers(3)
        if damage == 0:
            for bit in rng.integers(0, 8 * len(data), rng.integers(1, 4)):
                data[bit // 8] ^= 0x80 >> (bit % 8)
        elif damage == 1:
            data = data[: rng.integers(0, len(data))]
        else:
            data += bytes(rng.integers(1, 3))
        plain = unpack(bytes(data))
        try:
            value = SPEC.decode("Superframe", bytes(data), check_constraints=True)
        except Exception:
            assert plain is None
            given_up += 1
            continue
        if plain is None:
            given_up += 1
            continue
        answered += 1
        header, objects = plain
        assert {**header, "id": header["id"].to_bytes(4, "big")} == {
            k: v for k, v in value.items() if k != "objects"
        }
        assert objects.tolist() == [[obj[n] for n in NAMES] for obj in value["objects"]]
    assert answered > 300 and given_up > 300
