"""Copies of SUMO input files whose outputs (meandata, detectors, timed events, device files) go into the run.

SUMO resolves a relative path inside an additional or route file against that file's folder
(sumo.dlr.de/docs/Basics/Using_the_Command_Line_Applications.html#relative_paths). A copy in the run
folder therefore has its output attributes pointed at RUN/sumo/ and its known input attributes made
absolute; a file that defines no output, itself or in a file it `<include>`s, is not copied (SUMO reads
the original). An included file that defines outputs is copied the same way and its copy included.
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
DEVICE_OUTPUT_PARAMS = frozenset(("device.ssm.file", "device.toc.file"))
"""`<param key=... value=FILE>` of a vehicle or vType naming a device's output (sumo.dlr.de/docs/Simulation/
Output/SSM_Device.html, ToC_Device.html)."""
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


def _output_attribute(element: ElementTree.Element) -> str | None:
    """The attribute of `element` that names an output file, if it names one."""
    if element.tag == "param":
        return "value" if element.get("key") in DEVICE_OUTPUT_PARAMS and element.get("value") else None
    attr = OUTPUT_ATTRIBUTES.get(element.tag)
    return attr if attr and element.get(attr) else None


def _included(element: ElementTree.Element, base: Path) -> Path | None:
    href = element.get("href") if element.tag == "include" else None
    return (base / href).resolve() if href else None


def has_outputs(path: Path, _seen: set[Path] | None = None) -> bool:
    """Whether an input file, or a file it includes, defines an output file (so that a copy is needed).
    Read as a stream, each element dropped once seen: route files can be hundreds of MB."""
    seen = set() if _seen is None else _seen
    if path in seen:
        return False
    seen.add(path)
    includes = []
    try:
        with open_input(path) as f:
            for event, element in ElementTree.iterparse(f, events=("start", "end")):
                if event == "end":
                    element.clear()
                elif _output_attribute(element):
                    return True
                elif (included := _included(element, path.parent)) is not None:
                    includes.append(included)
    except (ElementTree.ParseError, OSError, EOFError) as exc:
        raise SumoError(f"sumo: {path}: not well-formed XML ({exc})") from None
    return any(p.is_file() and has_outputs(p, seen) for p in includes)


def copy_with_outputs_placed(
    path: Path, placer: OutputPlacer, dest_dir: Path, copies: dict[Path, Path]
) -> Path:
    """Write a copy of input file `path` into dest_dir with outputs placed by `placer`, input paths absolute
    and included files with outputs copied too; returns the copy's path (uncompressed, name without .gz).
    `copies` (original -> copy) is updated, and an original already in it is not copied again."""
    if path in copies:
        return copies[path]
    tree = _parse(path)
    base = path.parent
    dest = copies[path] = dest_dir / _free_copy_name(path.name.removesuffix(".gz"), dest_dir, copies)
    for element in tree.iter():
        out_attr = _output_attribute(element)
        if out_attr:
            element.set(out_attr, placer.place(element.get(out_attr), base))
        for attr in INPUT_ATTRIBUTES.get(element.tag, ()):
            if element.get(attr):
                element.set(attr, str((base / element.get(attr)).resolve()))
        included = _included(element, base)
        if included is not None and included.is_file() and has_outputs(included):
            element.set("href", str(copy_with_outputs_placed(included, placer, dest_dir, copies)))
    tree.write(dest, encoding="UTF-8", xml_declaration=True)
    return dest


def _free_copy_name(name: str, folder: Path, copies: dict[Path, Path]) -> str:
    stem, dot, suffix = name.partition(".")
    taken = set(copies.values())
    candidate, k = name, 2
    while (folder / candidate).exists() or folder / candidate in taken:
        candidate, k = f"{stem}-{k}{dot}{suffix}", k + 1
    return candidate


def _parse(path: Path) -> ElementTree.ElementTree:
    try:
        with open_input(path) as f:
            return ElementTree.parse(f)
    except (ElementTree.ParseError, OSError, EOFError) as exc:
        raise SumoError(f"sumo: {path}: not well-formed XML ({exc})") from None
