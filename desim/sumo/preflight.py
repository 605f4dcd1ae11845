"""Check SUMO inputs before libsumo loads them in-process.

SUMO 1.28 from PyPI crashes the whole process (segmentation fault), both as libsumo and as
the `sumo` binary, on a malformed or incomplete network file instead of reporting an error.
So before libsumo starts, every input file named by the configuration is parsed as XML (gzip
compressed when its name ends in .gz, as SUMO reads it), and the `sumo` binary loads the scenario
once in a subprocess (one step): its error message, or its crash, becomes a one-line SumoError while
the desim process survives.
"""

import gzip
import signal
import subprocess
from pathlib import Path
from xml.etree import ElementTree

from sumo import SUMO_HOME

from desim.errors import SumoError
from desim.sumo.option_names import file_list

SUMO_BINARY = Path(SUMO_HOME) / "bin" / "sumo"
INPUT_OPTIONS = ("net-file", "route-files", "additional-files")


def input_files(sumocfg: Path, extra_route_files: list[Path] = ()) -> list[Path]:
    """Files a SUMO configuration loads (net, routes, additionals), resolved against its folder."""
    try:
        root = ElementTree.parse(sumocfg).getroot()
    except ElementTree.ParseError as exc:
        raise SumoError(f"sumo: {sumocfg}: not well-formed XML ({exc})") from None
    files: list[Path] = []
    for option in INPUT_OPTIONS:
        for node in root.iter(option):
            files += file_list(node.get("value"), sumocfg.parent)
    return files + [Path(p) for p in extra_route_files]


def open_input(path: Path):
    """A SUMO input file opened for reading bytes: gunzipped when its name ends in .gz, as SUMO reads it."""
    return gzip.open(path) if path.suffix == ".gz" else path.open("rb")


def check_xml(files: list[Path]) -> None:
    """Every file exists and is well-formed XML, else SumoError naming the file."""
    for path in files:
        if not path.is_file():
            raise SumoError(f"sumo: file not found: {path}")
        try:
            with open_input(path) as f:
                for _ in ElementTree.iterparse(f):
                    pass
        except (ElementTree.ParseError, OSError, EOFError) as exc:
            raise SumoError(f"sumo: {path}: not well-formed XML ({exc})") from None


def load_once(sumo_args: list[str], end_s: float = 0.0, timeout_s: float = 300.0) -> None:
    """Let the sumo binary load the scenario and run it to `end_s` in a subprocess; SumoError if it fails.

    `end_s` is one step after the begin: an end at the begin is refused by SUMO when an additional file
    defines meandata ("End before or at begin for meandata dump")."""
    proc = subprocess.run(
        [str(SUMO_BINARY), *sumo_args, "--end", seconds_text(end_s)],
        capture_output=True,
        text=True,
        timeout=timeout_s,
    )
    if proc.returncode == 0:
        return
    lines = (proc.stderr + proc.stdout).splitlines()
    error = next((ln.removeprefix("Error: ").strip() for ln in lines if ln.startswith("Error:")), "")
    if error:
        raise SumoError(f"sumo: {error}")
    if proc.returncode < 0:
        raise SumoError(
            f"sumo: SUMO crashed loading the scenario ({signal_name(-proc.returncode)}); "
            "its network or an additional file is not valid SUMO input"
        )
    raise SumoError(
        f"sumo: SUMO crashed loading the scenario (exit status {proc.returncode}); "
        "its network or an additional file is not valid SUMO input"
    )


def seconds_text(t_s: float) -> str:
    """A time as a SUMO option value: microsecond precision, no trailing zeros ('0', '3600.5')."""
    return f"{t_s:.6f}".rstrip("0").rstrip(".")


def signal_name(number: int) -> str:
    """'signal 11, SIGSEGV' for a signal number."""
    try:
        return f"signal {number}, {signal.Signals(number).name}"
    except ValueError:
        return f"signal {number}"
