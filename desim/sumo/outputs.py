"""Where SUMO's own output files go: one folder of the run (RUN/sumo/), one file per original path.

A SUMO configuration names its outputs (tripinfo-output, <log>, meandata `file=` ...) relative to
the file that names them, so a run would write into the scenario's folder (often read-only, e.g. the
scenarios inside the eclipse-sumo package) and two runs would overwrite each other. Each distinct
original path gets one file in RUN/sumo/ under its own name; two outputs naming the same file keep
sharing it (SUMO lets several meandata definitions write into one file); two different files with the
same name get -2, -3 ... (our choice).
"""

import re
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from desim.errors import ConfigError

NOT_A_FILE = frozenset(("", "nul", "/dev/null", "stdout", "stderr", "-"))
"""Output values SUMO treats as devices, not files (utils/iodevices/OutputDevice.cpp, SUMO 1.28)."""
SOCKET = re.compile(r"^[\w.-]+:\d+$")
"""host:port: SUMO writes such an output to a socket."""


def is_file_value(value: str) -> bool:
    """Whether an output value names a file (not stdout, nul or a socket)."""
    return value.strip().lower() not in NOT_A_FILE and not SOCKET.match(value.strip())


@dataclass
class OutputPlacer:
    """Maps each original output path (absolute) to its file in `folder`; see the module docstring."""

    folder: Path
    placed: dict[Path, Path] = field(default_factory=dict)

    def place(self, value: str, base: Path) -> str:
        """The new value of an output option or attribute `value` written relative to folder `base`."""
        if not is_file_value(value):
            return value
        original = (base / value).resolve()
        if original not in self.placed:
            self.placed[original] = self._free_name(original.name)
        return str(self.placed[original])

    def _free_name(self, name: str) -> Path:
        taken = set(self.placed.values())
        stem, dot, suffix = name.partition(".")
        candidate, k = self.folder / name, 2
        while candidate in taken:
            candidate, k = self.folder / f"{stem}-{k}{dot}{suffix}", k + 1
        return candidate


def make_prefix_folder(prefix: str | None, folder: Path) -> None:
    """Create the folder that SUMO's --output-prefix adds inside `folder`: SUMO prepends the prefix to the
    last component of every output path (`results/run1_` -> folder/results/run1_trips.xml, an absolute
    prefix too: SUMO 1.28, measured) and fails if that folder is missing. A prefix with `..` would leave
    the run folder and is refused."""
    parent = PurePosixPath(prefix or "").parent
    if parent == PurePosixPath("."):
        return
    if ".." in parent.parts:
        raise ConfigError(
            f"output-prefix: {prefix!r} leaves the run folder (..); allowed: a name or sub-folder"
        )
    (folder / str(parent).lstrip("/")).mkdir(parents=True, exist_ok=True)
