"""The pickled ASN.1 specification (desim.messages.codec's cache) decodes and encodes as a fresh compile."""

import asn1tools
import numpy as np

from desim.messages import codec, encode_bsms
from tests.unit.messages.test_bsm_uper import random_fields


def _round_trips(spec, frames: list[bytes]) -> list[tuple]:
    """Each frame's decoded BSM and the bytes `spec` encodes it back to."""
    out = []
    for data in frames:
        frame = spec.decode("MessageFrame", data, check_constraints=True)
        bsm = spec.decode("BasicSafetyMessage", frame["value"], check_constraints=True)
        out.append((bsm, spec.encode("BasicSafetyMessage", bsm, check_constraints=True)))
    return out


def test_cached_spec_works_as_a_fresh_compile(tmp_path):
    frames = encode_bsms(random_fields(300, np.random.default_rng(5)))
    fresh = asn1tools.compile_files([str(m) for m in codec.MODULES], "uper", numeric_enums=True)
    expected = _round_trips(fresh, frames)
    assert _round_trips(codec._compiled(cache_dir=tmp_path), frames) == expected  # compiled, cache written
    assert len(list(tmp_path.glob("asn1-uper-*.pickle"))) == 1
    assert _round_trips(codec._compiled(cache_dir=tmp_path), frames) == expected  # read from the cache


def test_a_damaged_or_stale_cache_is_compiled_again(tmp_path):
    frames = encode_bsms(random_fields(20, np.random.default_rng(1)))
    codec._compiled(cache_dir=tmp_path)
    (cached,) = tmp_path.glob("asn1-uper-*.pickle")
    cached.write_bytes(b"not a pickle")
    (tmp_path / "asn1-uper-0000.pickle").write_bytes(b"stale")
    spec = codec._compiled(cache_dir=tmp_path)
    assert _round_trips(spec, frames) == _round_trips(codec.SPEC, frames)
    assert [p.name for p in tmp_path.glob("asn1-uper-*.pickle")] == [cached.name]
    assert cached.read_bytes() != b"not a pickle"


def test_an_unwritable_cache_folder_still_compiles(tmp_path):
    frames = encode_bsms(random_fields(20, np.random.default_rng(2)))
    blocked = tmp_path / "file"
    blocked.write_text("")  # a file where the folder should be: the cache cannot be written
    assert _round_trips(codec._compiled(cache_dir=blocked), frames) == _round_trips(codec.SPEC, frames)
