"""A foreign .sumocfg made runnable by desim: the copy SUMO starts from, written into the run folder.

What the copy changes (each said in a note and in RUN/sumo/README.md):
- GUI-only options are dropped: `sumo` refuses some of them (osg-view: unknown option; gui-settings-file:
  a missing file is an error) and none has an effect without a GUI;
- relative input paths become absolute (SUMO resolves them against the configuration's folder, which
  the copy leaves);
- output files (tripinfo-output, <log>, ... and meandata/detector `file=` attributes of additional and
  route files and the files they include, see desim.sumo.additionals) go into RUN/sumo/
  (desim.sumo.outputs), as do those named in `sumo.extra_args` (desim.sumo.extra_args);
- <begin> is kept: the run's t = 0 is SUMO's begin (our choice: desim's tables count seconds from the
  start of the run; SUMO's own outputs keep SUMO's clock). The end is given by desim (bridge).
"""

from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from desim.errors import ConfigError
from desim.sumo import additionals
from desim.sumo.extra_args import rewrite as extra_args_rewrite
from desim.sumo.extra_args import value_of as extra_args_value
from desim.sumo.option_names import (
    COPIED_IF_OUTPUTS,
    GUI_ONLY_OPTIONS,
    INPUT_FILE_OPTIONS,
    OUTPUT_FILE_OPTIONS,
    SYNONYMS,
    file_list,
)
from desim.sumo.outputs import OutputPlacer, make_prefix_folder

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
    """Original additional or route file -> its copy in RUN/sumo/input/."""
    extra_args: tuple[str, ...] = ()
    """`sumo.extra_args` as SUMO gets them (outputs placed, GUI-only options dropped)."""
    output_prefix: str | None = None
    """SUMO's output-prefix (prepended to each output's file name; its folder made in RUN/sumo/)."""

    def notes(self) -> list[str]:
        """What a user should be told about the rewrite (nothing for a configuration it leaves alone)."""
        notes = []
        if self.dropped:
            notes.append(f"GUI-only SUMO options ignored: {', '.join(self.dropped)}")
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


def prepare(sumocfg: Path, run_folder: Path, extra_args: list[str] = ()) -> PreparedConfig:
    """Write the run's copy of `sumocfg` (and of additional and route files with outputs) under RUN/sumo/,
    and rewrite `extra_args` (the scenario's sumo.extra_args, paths relative to the working directory)."""
    tree = _parse(sumocfg)
    sumo_dir = run_folder / "sumo"
    input_dir = sumo_dir / "input"
    input_dir.mkdir(parents=True, exist_ok=True)
    placer, base = OutputPlacer(sumo_dir), sumocfg.parent
    dropped: list[str] = []
    copies: dict[Path, Path] = {}

    def copy_if_outputs(path: Path) -> Path:
        if path not in copies and path.is_file() and additionals.has_outputs(path):
            additionals.copy_with_outputs_placed(path, placer, input_dir, copies)
        return copies.get(path, path)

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
            elif name in COPIED_IF_OUTPUTS:
                node.set(
                    "value", ",".join(str(copy_if_outputs(p)) for p in file_list(node.get("value"), base))
                )
            elif name in INPUT_FILE_OPTIONS:
                node.set("value", ",".join(str(p) for p in file_list(node.get("value"), base)))
    args, dropped_args = extra_args_rewrite(list(extra_args), placer, copy_if_outputs, Path.cwd())
    prefix = extra_args_value(args, "output-prefix")
    if prefix is None:
        prefix = next((n.get("value") for n in tree.iter("output-prefix") if n.get("value")), None)
    make_prefix_folder(prefix, sumo_dir)
    begin_s = configured_time_s(sumocfg, "begin") or 0.0
    path = input_dir / sumocfg.name
    tree.write(path, encoding="UTF-8", xml_declaration=True)
    dropped_all = (*dropped, *dropped_args)
    return PreparedConfig(
        path, sumocfg, begin_s, dropped_all, dict(placer.placed), copies, tuple(args), prefix
    )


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
        "Output files (original path -> file here"
        + (
            f"; SUMO's output-prefix `{prepared.output_prefix}` is prepended to each name"
            if prepared.output_prefix
            else ""
        )
        + "):",
        *(f"- `{src}` -> `{dst.name}`" for src, dst in prepared.outputs.items()),
        "",
        "Additional and route files copied with their outputs redirected (original -> copy):",
        *(f"- `{src}` -> `input/{dst.name}`" for src, dst in prepared.copies.items()),
    ]
    path = folder / "README.md"
    path.write_text("\n".join(lines) + "\n")
    return path
