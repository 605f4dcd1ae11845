"""A module's numba cache is dropped when a file its compiled functions call into changes, and kept
otherwise (desim.numba_cache)."""

from desim.numba_cache import depends_on


def test_the_cache_goes_when_a_dependency_changes_and_stays_otherwise(tmp_path):
    module, dependency = tmp_path / "caller.py", tmp_path / "callee.py"
    module.write_text("x = 1\n")
    dependency.write_text("def f(): return 1\n")
    cache = tmp_path / "__pycache__"

    def cached(*names):
        cache.mkdir(exist_ok=True)
        for name in names:
            (cache / name).write_bytes(b"compiled")

    cached("caller.f-1.py311.nbi", "caller.f-1.py311.1.nbc", "other.g-1.py311.nbi")
    depends_on(str(module), str(dependency))  # no digest yet: what is there may be stale
    assert sorted(p.name for p in cache.iterdir()) == ["caller.depends", "other.g-1.py311.nbi"]

    cached("caller.f-1.py311.nbi", "caller.f-1.py311.1.nbc")
    depends_on(str(module), str(dependency))  # unchanged: kept
    assert (cache / "caller.f-1.py311.nbi").exists() and (cache / "caller.f-1.py311.1.nbc").exists()

    dependency.write_text("def f(): return 2\n")
    depends_on(str(module), str(dependency))  # changed: dropped
    assert not (cache / "caller.f-1.py311.nbi").exists() and (cache / "other.g-1.py311.nbi").exists()
