"""Copies of SUMO additional files whose outputs (meandata, detectors, timed events) go into the run.

SUMO resolves a relative path inside an additional file against that file's folder
(sumo.dlr.de/docs/Basics/Using_the_Command_Line_Applications.html#relative_paths). A copy in the run
folder therefore has its output attributes pointed at RUN/sumo/ and its known input attributes made
absolute; a file with no output attribute is not copied (SUMO reads the original).
"""

from pathlib import Path
from xml.etree import ElementTree

from desim.errors import SumoError
from desim.sumo.outputs import OutputPlacer
from desim.sumo.preflight import open_input

OUTPUT_ATTRIBUTES: dict[str, str] = {
    **dict.fromkeys(("edgeData", "laneData", "edgeRelation", "tazRelation"), "file"),
    **dict.fromkeys(("inductionLoop", "e1Detector", "instantInductionLoop"), "file"),
    **dict.fromkeys(("laneAreaDetector", "e2Detector", "multiLaneAreaDetector"), "file"),
    **dict.fromkeys(("entryExitDetector", "e3Detector", "routeProbe", "vTypeProbe"), "file"),
    "timedEvent": "dest",
    "calibrator": "output",
}
"""Element -> attribute naming an output file, from SUMO's docs of detectors, meandata, calibrators and
timed events (sumo.dlr.de/docs/Simulation/Output/, Simulation/Calibrator.html), SUMO 1.28."""
INPUT_ATTRIBUTES: dict[str, tuple[str, ...]] = {
    "rerouter": ("file",),
    "variableSpeedSign": ("file",),
    "include": ("href",),
    "poi": ("imgFile",),
    "poly": ("imgFile",),
    "vType": ("imgFile", "osgFile"),
    "edgeData": ("edgesFile",),
    "laneData": ("edgesFile",),
}
"""Element -> attributes naming an input file that a copy must keep finding (same sources)."""


def has_outputs(path: Path) -> bool:
    """Whether an additional file defines an output file (so that a copy is needed)."""
    return any(element.get(OUTPUT_ATTRIBUTES.get(element.tag, "")) for element in _parse(path).iter())


def copy_with_outputs_placed(path: Path, placer: OutputPlacer, dest_dir: Path) -> Path:
    """Write a copy of additional file `path` into dest_dir with outputs placed by `placer` and input
    paths absolute; returns the copy's path (uncompressed, name without .gz)."""
    tree = _parse(path)
    base = path.parent
    for element in tree.iter():
        out_attr = OUTPUT_ATTRIBUTES.get(element.tag)
        if out_attr and element.get(out_attr):
            element.set(out_attr, placer.place(element.get(out_attr), base))
        for attr in INPUT_ATTRIBUTES.get(element.tag, ()):
            if element.get(attr):
                element.set(attr, str((base / element.get(attr)).resolve()))
    dest = dest_dir / _free_copy_name(path.name.removesuffix(".gz"), dest_dir)
    tree.write(dest, encoding="UTF-8", xml_declaration=True)
    return dest


def _free_copy_name(name: str, folder: Path) -> str:
    stem, dot, suffix = name.partition(".")
    candidate, k = name, 2
    while (folder / candidate).exists():
        candidate, k = f"{stem}-{k}{dot}{suffix}", k + 1
    return candidate


def _parse(path: Path) -> ElementTree.ElementTree:
    try:
        with open_input(path) as f:
            return ElementTree.parse(f)
    except (ElementTree.ParseError, OSError, EOFError) as exc:
        raise SumoError(f"sumo: {path}: not well-formed XML ({exc})") from None
