"""The compiled ASN.1 modules (UPER, compiled once at import) and strict decoding to `DecodeError`.

Compiling the two modules takes ~70 ms, a twentieth of a run's start; the compiled specification is kept
pickled in __pycache__ beside this file, keyed by the modules' text and the asn1tools version, and
compiled again whenever either differs (or the folder is unwritable), as Python keeps its .pyc files.
"""

import hashlib
import os
import pickle
from pathlib import Path

import asn1tools

_HERE = Path(__file__).resolve().parent
MODULES = (_HERE / "j2735_subset.asn", _HERE / "superframe_subset.asn")


def _compiled(modules=MODULES, cache_dir: Path = _HERE / "__pycache__"):
    """The modules compiled for UPER with numeric enums, from the cache when it holds this compilation."""
    key = hashlib.sha256(f"{asn1tools.__version__} uper numeric_enums".encode())
    for module in modules:
        key.update(module.read_bytes())
    cached = cache_dir / f"asn1-uper-{key.hexdigest()[:20]}.pickle"
    try:
        return pickle.loads(cached.read_bytes())
    except Exception:  # none, damaged or unreadable (any unpickling failure): compiled again
        pass
    spec = asn1tools.compile_files([str(m) for m in modules], "uper", numeric_enums=True)
    try:
        cache_dir.mkdir(exist_ok=True)
        for stale in cache_dir.glob("asn1-uper-*.pickle"):
            stale.unlink(missing_ok=True)
        partial = cached.with_suffix(f".{os.getpid()}.tmp")
        partial.write_bytes(pickle.dumps(spec))
        partial.replace(cached)  # whole or not at all: another process may be reading it
    except OSError:  # unwritable: compiled at every import
        pass
    return spec


SPEC = _compiled()


class DecodeError(ValueError):
    """An undecodable message; `kind` (truncated, out_of_range, malformed, not_bsm) is the cause to count."""

    def __init__(self, kind: str, detail: str):
        super().__init__(f"{kind}: {detail}")
        self.kind = kind


def decode(type_name: str, data: bytes) -> dict:
    """UPER-decode `data` as `type_name` with every range checked; any failure -> DecodeError."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise DecodeError("malformed", f"expected bytes, got {type(data).__name__}")
    try:
        return SPEC.decode(type_name, bytes(data), check_constraints=True)
    except asn1tools.codecs.OutOfDataError as error:
        raise DecodeError("truncated", str(error)) from error
    except asn1tools.ConstraintsError as error:
        raise DecodeError("out_of_range", str(error)) from error
    except Exception as error:  # the decoder's other failures (bad enum index, unsupported length...)
        raise DecodeError("malformed", f"{type(error).__name__}: {error}") from error
