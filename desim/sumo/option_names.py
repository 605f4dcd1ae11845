"""SUMO's option names that desim treats specially (SUMO 1.28), for configurations and command lines.

Kept in one place so that the run's copy of a .sumocfg (desim.sumo.sumocfg), the rewrite of
`sumo.extra_args` (desim.sumo.extra_args) and the scenario check (desim.config) agree.
"""

from pathlib import Path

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
COPIED_IF_OUTPUTS = frozenset(("additional-files", "route-files"))
"""Input options whose files may define outputs (detectors, meandata, device parameters, includes):
copied into the run when they do (desim.sumo.additionals)."""
SYNONYMS = {"net": "net-file", "routes": "route-files", "additional": "additional-files", "log-file": "log"}
"""Long synonyms SUMO accepts for these options (`sumo --help`)."""
SHORT_OPTIONS = {
    "c": "configuration-file",
    "n": "net-file",
    "r": "route-files",
    "a": "additional-files",
    "w": "weight-files",
    "b": "begin",
    "e": "end",
    "l": "log",
    "g": "gui-settings-file",
    "Q": "quit-on-end",
    "G": "game",
    "S": "start",
    "d": "delay",
    "B": "breakpoints",
    "m": "edgedata-files",
    "N": "alternative-net-file",
    "D": "demo",
    "T": "disable-textures",
}
"""One-letter options of `sumo --help` (SUMO 1.28) that name an option listed here or set by desim."""
SET_BY_DESIM = {
    "configuration-file": "scenario.sumo_config",
    "begin": "the <begin> of scenario.sumo_config",
    "end": "simulation.duration_s",
    "step-length": "simulation.step_length_s",
    "seed": "simulation.seed",
    "no-step-log": "desim (SUMO's step log is off)",
    "collision.action": "sumo.collision_action",
    "collision.check-junctions": "sumo.check_junctions",
    "collision.mingap-factor": "desim (0: only physical overlap is a collision)",
}
"""Options desim passes to SUMO itself, and where a user sets them instead: SUMO refuses an option
given twice on its command line ("Could not parse commandline options")."""


def file_list(value: str | None, base: Path) -> list[Path]:
    """The files of a FILE option's value (comma- or space-separated, as SUMO reads it), resolved against
    `base` (the configuration's folder, or the working folder for the command line)."""
    return [(base / name).resolve() for name in (value or "").replace(",", " ").split()]


def canonical(name: str) -> str:
    """The long name of an option as written on a command line (`--end`, `-e`) or in a configuration."""
    if name.startswith("--"):
        name = name[2:]
    elif name.startswith("-"):
        name = SHORT_OPTIONS.get(name[1:], name[1:])
    return SYNONYMS.get(name, name)
