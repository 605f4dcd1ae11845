"""Layers: no desim module imports one of a layer above it (DESIGN: the data flow of a run, bottom up:
geometry / kernel / messages -> world, sumo -> perception -> radio -> fusion -> truth, control ->
apps -> experiment, cli)."""

import ast
from pathlib import Path

import pytest

DESIM = Path(__file__).resolve().parents[2] / "desim"
TOP = ("perception", "net", "fusion", "truth", "control", "apps", "experiment", "cli")
FORBIDDEN = {
    "geometry": {"*"},
    "kernel": {"*"},
    "messages": {"*", "geometry"},
    "world": set(TOP) | {"sumo", "messages"},
    "sumo": set(TOP),
    "perception": set(TOP) - {"perception"},
    "net": set(TOP) - {"net"},
    "fusion": set(TOP) - {"fusion", "perception"},
    "truth": {"net", "control", "experiment", "cli"},
    "control": {"net", "truth", "apps", "experiment", "cli"},
    "apps": {"experiment", "cli"},
}
"""Layer -> the desim top-level names its modules must not import; with "*": every name but the
others listed (and itself)."""


INFRASTRUCTURE = {"numba_cache", "fused"}
"""Helpers of compiled code (numba's cache, the fused multiply-add) that every layer may import."""


def _layer(name: str) -> str:
    """A top-level name's layer: a module's compiled part (`geometry_core`) is its module's layer."""
    return name.removesuffix(".py").removesuffix("_core")


def layer_of(path: Path) -> str:
    return _layer(path.relative_to(DESIM).parts[0])


def imported_layers(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module == "desim":  # from desim import x, y
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("desim."):
            names.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            names |= {a.name.split(".")[1] for a in node.names if a.name.startswith("desim.")}
    return {_layer(n) for n in names} - {layer_of(path)} - INFRASTRUCTURE


@pytest.mark.parametrize("path", sorted(DESIM.rglob("*.py")), ids=lambda p: str(p.relative_to(DESIM)))
def test_no_import_from_a_higher_layer(path):
    layer = layer_of(path)
    rule = FORBIDDEN.get(layer, set())
    imported = imported_layers(path)
    bad = imported - (rule - {"*"}) if "*" in rule else imported & rule
    assert not bad, f"{path.relative_to(DESIM)} ({layer}) imports {sorted(bad)}"
