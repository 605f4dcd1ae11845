"""Numba's on-disk cache of a module whose compiled functions call compiled code in other files.

numba keys a cached function by its own source file only: a caller's cache outlives a change in a callee
defined elsewhere, and would run the old callee. `depends_on(__file__, other, ...)` at the caller's import
removes the caller's cache files when the other sources differ from those it was cached with (a digest
kept beside the cache), so numba compiles it again. A cache numba keeps elsewhere (NUMBA_CACHE_DIR, an
unwritable source tree) is not seen: clear it by hand after changing a callee.
"""

import hashlib
from pathlib import Path


def depends_on(module_file: str, *dependency_files: str) -> None:
    """Drop module_file's numba cache (beside it in __pycache__) if dependency_files changed since."""
    source = Path(module_file)
    cache = source.parent / "__pycache__"
    digest = hashlib.sha256(b"".join(Path(f).read_bytes() for f in dependency_files)).hexdigest()[:20]
    stamp = cache / f"{source.stem}.depends"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:  # none yet
        pass
    try:
        for cached in cache.glob(f"{source.stem}.*.nb[ic]"):
            cached.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # unwritable: numba keeps no cache here either
        pass
