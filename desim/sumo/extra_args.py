"""`sumo.extra_args` made safe to pass: options desim sets refused, GUI-only ones dropped, outputs placed.

SUMO resolves a path given on its command line against the working directory, so an output named there
(`--tripinfo-output trips.xml`) would land wherever desim was started: it goes into RUN/sumo/ like the
configuration's outputs, and an additional or route file named there that defines outputs is copied
(desim.sumo.additionals). GUI-only options are dropped with a note, as in the configuration. An option
that desim passes itself (option_names.SET_BY_DESIM) is refused: SUMO refuses an option given twice.
"""

from dataclasses import dataclass
from pathlib import Path

from desim.sumo.option_names import (
    COPIED_IF_OUTPUTS,
    GUI_ONLY_OPTIONS,
    OUTPUT_FILE_OPTIONS,
    SET_BY_DESIM,
    canonical,
    file_list,
)


@dataclass(frozen=True, slots=True)
class Option:
    """One option of a SUMO command line: its long name, the tokens it was written as, its value."""

    name: str
    flag: str
    """How it was written (`--end`, `-e`), without an `=value`."""
    value: str | None
    """None: a switch without a value (`--verbose`)."""
    joined: bool
    """Written as `--name=value` (one token)."""


def _is_value(token: str) -> bool:
    if not token.startswith("-"):
        return True
    try:
        float(token)  # --time-to-teleport -1
    except ValueError:
        return False
    return True


def parse(args: list[str]) -> list[Option]:
    """The options of a SUMO command line (extra_args: every token an option or the value after one)."""
    options, i = [], 0
    while i < len(args):
        token = args[i]
        if not token.startswith("-") or len(token) < 2:
            raise ValueError(f"{token!r} is not an option (options start with - or --)")
        if "=" in token:
            flag, value = token.split("=", 1)
            options.append(Option(canonical(flag), flag, value, True))
            i += 1
        elif i + 1 < len(args) and _is_value(args[i + 1]):
            options.append(Option(canonical(token), token, args[i + 1], False))
            i += 2
        else:
            options.append(Option(canonical(token), token, None, False))
            i += 1
    return options


def refused(args: list[str]) -> str | None:
    """Why `sumo.extra_args` cannot be passed (one line), or None."""
    try:
        options = parse(args)
    except ValueError as exc:
        return str(exc)
    for option in options:
        if option.name in SET_BY_DESIM:
            return f"{option.flag} is set by desim; set {SET_BY_DESIM[option.name]} instead"
    return None


def option_names(args: list[str]) -> set[str]:
    """Long names of the options in a command line that `refused` accepts."""
    return {option.name for option in parse(args)}


def value_of(args: list[str], name: str) -> str | None:
    """The value of the last option `name` (long name) in a command line, if it has one."""
    values = [option.value for option in parse(args) if option.name == name]
    return values[-1] if values else None


def _tokens(option: Option, value: str | None) -> list[str]:
    if value is None:
        return [option.flag]
    return [f"{option.flag}={value}"] if option.joined else [option.flag, value]


def rewrite(args: list[str], placer, copy_if_outputs, cwd: Path) -> tuple[list[str], list[str]]:
    """(the arguments to pass, the GUI-only options dropped). `placer`: desim.sumo.outputs.OutputPlacer;
    `copy_if_outputs(path)`: the file SUMO should read for an additional or route file (a copy if it
    defines outputs)."""
    kept, dropped = [], []
    for option in parse(args):
        value = option.value
        if option.name in GUI_ONLY_OPTIONS:
            dropped.append(option.name)
            continue
        if option.name in OUTPUT_FILE_OPTIONS and value is not None:
            value = placer.place(value, cwd)
        elif option.name in COPIED_IF_OUTPUTS and value is not None:
            value = ",".join(str(copy_if_outputs(p)) for p in file_list(value, cwd))
        kept += _tokens(option, value)
    return kept, dropped
