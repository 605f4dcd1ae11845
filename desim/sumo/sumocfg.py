"""A foreign .sumocfg made runnable by desim: the copy SUMO starts from, written into the run folder.

What the copy changes (each said in a note and in RUN/sumo/README.md):
- GUI-only options are dropped: `sumo` refuses some of them (osg-view: unknown option; gui-settings-file:
  a missing file is an error) and none has an effect without a GUI;
- relative input paths become absolute (SUMO resolves them against the configuration's folder, which
  the copy leaves);
- output files (tripinfo-output, <log>, ... and meandata/detector `file=` attributes of additional
  files, see desim.sumo.additionals) go into RUN/sumo/ (desim.sumo.outputs);
- <begin> is kept: the run's t = 0 is SUMO's begin (our choice: desim's tables count seconds from the
  start of the run; SUMO's own outputs keep SUMO's clock). The end is given by desim (bridge).
"""

from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from desim.errors import ConfigError
from desim.sumo import additionals
from desim.sumo.outputs import OutputPlacer

GUI_ONLY_OPTIONS = frozenset(
    "gui-settings-file quit-on-end game game.mode start delay breakpoints edgedata-files"  # noqa: SIM905 (a word list)
    " alternative-net-file selection-file demo disable-textures registry-viewport window-size"
    " window-pos tracker-interval gui-testing gui-testing-debug gui-testing.setting-output osg-view".split()
)
"""The <gui_only> section of `sumo --save-template` (SUMO 1.28), plus osg-view (sumo-gui built with
OpenSceneGraph). Options inside a <gui_only> element are dropped too."""
INPUT_FILE_OPTIONS = frozenset(
    "net-file route-files additional-files weight-files load-state"  # noqa: SIM905 (a word list)
    " fcd-output.filter-edges.input-file device.ssm.filter-edges.input-file astar.all-distances"
    " astar.landmark-distances phemlight-path device.fcd-replay.files".split()
)
"""Input options of type FILE in `sumo --save-schema` (SUMO 1.28)."""
OUTPUT_FILE_OPTIONS = frozenset(
    "netstate-dump emission-output battery-output elechybrid-output chargingstations-output"  # noqa: SIM905 (a word list)
    " overheadwiresegments-output substations-output fcd-output person-fcd-output full-output"
    " queue-output vtk-output amitran-output summary-output person-summary-output tripinfo-output"
    " personinfo-output vehroute-output personroute-output link-output railsignal-block-output"
    " railsignal-vehicle-output bt-output lanechange-output stop-output collision-output"
    " edgedata-output lanedata-output statistic-output deadlock-output save-state.files save-state.prefix"
    " pedestrian.jupedsim.wkt pedestrian.jupedsim.py device.rerouting.output log message-log"
    " error-log device.taxi.dispatch-algorithm.output device.taxi.idle-algorithm.output"
    " device.ssm.file device.toc.file".split()
)
"""Output options naming a file in `sumo --save-schema` (SUMO 1.28): FILE options of <output>, <report>,
routing and taxi devices, and the string-typed device.ssm.file / device.toc.file."""
SYNONYMS = {"net": "net-file", "routes": "route-files", "additional": "additional-files", "log-file": "log"}
"""Long synonyms SUMO accepts for these options (`sumo --help`)."""
GUI_SECTION = "gui_only"


@dataclass(frozen=True)
class PreparedConfig:
    """The rewritten configuration of one run and what was changed."""

    path: Path
    """The copy SUMO starts from (RUN/sumo/input/<name>.sumocfg)."""
    original: Path
    begin_s: float
    """SUMO's <begin> (s): the SUMO time of the run's t = 0."""
    dropped: tuple[str, ...]
    outputs: dict[Path, Path]
    """Original output path -> its file in RUN/sumo/."""
    copies: dict[Path, Path]
    """Original additional file -> its copy in RUN/sumo/input/."""

    def notes(self) -> list[str]:
        """What a user should be told about the rewrite (nothing for a configuration it leaves alone)."""
        notes = []
        if self.dropped:
            notes.append(f"{self.original.name}: GUI-only options ignored: {', '.join(self.dropped)}")
        if self.outputs:
            names = ", ".join(p.name for p in self.outputs.values())
            notes.append(f"SUMO's outputs go into the run folder's sumo/ ({names}); see sumo/README.md")
        if self.begin_s:
            notes.append(
                f"SUMO begins at {self.begin_s:g} s ({self.original.name}); desim's times count from there"
            )
        return notes


def sumo_time_s(text: str, where: str) -> float:
    """A SUMO time value (seconds, or [[d:]h:]m:s as SUMO's string2time reads it) in seconds."""
    try:
        parts = [float(p) for p in text.strip().split(":")]
    except ValueError:
        raise ConfigError(f"{where}: not a time (got {text!r}; seconds or h:m:s)") from None
    scales = (86400.0, 3600.0, 60.0, 1.0)[-len(parts) :] if len(parts) <= 4 else None
    if scales is None:
        raise ConfigError(f"{where}: not a time (got {text!r}; seconds or h:m:s)")
    return sum(p * s for p, s in zip(parts, scales, strict=True))


def configured_time_s(sumocfg: Path, option: str) -> float | None:
    """The <begin> or <end> of a SUMO configuration in seconds, if it sets one."""
    node = next((n for n in _parse(sumocfg).iter(option) if n.get("value") is not None), None)
    return None if node is None else sumo_time_s(node.get("value"), f"{sumocfg.name}: <{option}>")


def prepare(sumocfg: Path, run_folder: Path) -> PreparedConfig:
    """Write the run's copy of `sumocfg` (and of additional files with outputs) under RUN/sumo/."""
    tree = _parse(sumocfg)
    sumo_dir = run_folder / "sumo"
    input_dir = sumo_dir / "input"
    input_dir.mkdir(parents=True, exist_ok=True)
    placer, base = OutputPlacer(sumo_dir), sumocfg.parent
    dropped: list[str] = []
    copies: dict[Path, Path] = {}
    for section in list(tree.getroot()):
        for node in [section, *section]:
            if node.get("value") is None:
                continue
            name = SYNONYMS.get(node.tag, node.tag)
            if section.tag == GUI_SECTION or name in GUI_ONLY_OPTIONS:
                (section if node is not section else tree.getroot()).remove(node)
                dropped.append(name)
            elif name in OUTPUT_FILE_OPTIONS:
                node.set("value", placer.place(node.get("value"), base))
            elif name == "additional-files":
                node.set(
                    "value",
                    ",".join(str(_additional(p, placer, input_dir, copies)) for p in _paths(node, base)),
                )
            elif name in INPUT_FILE_OPTIONS:
                node.set("value", ",".join(str(p) for p in _paths(node, base)))
    begin_s = configured_time_s(sumocfg, "begin") or 0.0
    path = input_dir / sumocfg.name
    tree.write(path, encoding="UTF-8", xml_declaration=True)
    return PreparedConfig(path, sumocfg, begin_s, tuple(dropped), dict(placer.placed), copies)


def _paths(node: ElementTree.Element, base: Path) -> list[Path]:
    return [(base / name).resolve() for name in node.get("value").replace(",", " ").split()]


def _additional(path: Path, placer: OutputPlacer, input_dir: Path, copies: dict[Path, Path]) -> Path:
    if path not in copies and path.is_file() and additionals.has_outputs(path):
        copies[path] = additionals.copy_with_outputs_placed(path, placer, input_dir)
    return copies.get(path, path)


def _parse(sumocfg: Path) -> ElementTree.ElementTree:
    try:
        return ElementTree.parse(sumocfg)
    except (ElementTree.ParseError, OSError) as exc:
        raise ConfigError(f"{sumocfg}: not a readable SUMO configuration ({exc})") from None


def write_readme(prepared: PreparedConfig, folder: Path) -> Path:
    """RUN/sumo/README.md: what desim changed in the SUMO configuration of this run."""
    lines = [
        "# SUMO inputs and outputs of this run",
        "",
        f"SUMO ran `{prepared.path.relative_to(folder.parent)}`, desim's copy of `{prepared.original}`.",
        "Relative input paths were made absolute; desim passes step length, seed, collision options and",
        f"`--begin {prepared.begin_s:g}` / `--end` (begin + simulation.duration_s) on the command line.",
        f"The run's t = 0 is SUMO time {prepared.begin_s:g} s; SUMO's own files below keep SUMO's clock.",
        "",
        "GUI-only options ignored: " + (", ".join(prepared.dropped) or "none"),
        "",
        "Output files (original path -> file here):",
        *(f"- `{src}` -> `{dst.name}`" for src, dst in prepared.outputs.items()),
        "",
        "Additional files copied with their outputs redirected (original -> copy):",
        *(f"- `{src}` -> `input/{dst.name}`" for src, dst in prepared.copies.items()),
    ]
    path = folder / "README.md"
    path.write_text("\n".join(lines) + "\n")
    return path
