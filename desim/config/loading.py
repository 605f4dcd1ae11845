"""Loading a scenario: a TOML file, a bare .sumocfg or a built-in name -> a validated ScenarioConfig.

Every error becomes one ConfigError line naming the field or file and what is allowed.
"""

import tomllib
from pathlib import Path
from xml.etree import ElementTree

from pydantic import ValidationError

from desim.config.overrides import apply_override, parse_override
from desim.config.scenario import DEFAULT_STEP_LENGTH_S, ScenarioConfig
from desim.config.validation import format_validation_error
from desim.errors import ConfigError
from desim.sumo.sumocfg import configured_time_s

SCENARIO_ROOT = Path(__file__).resolve().parents[2] / "scenarios"
STUDIES = "studies"
"""scenarios/studies/ holds sweep and latency-budget files, not scenarios."""


def builtin_scenarios() -> list[str]:
    """Names like 'lane_change/setting1' of the scenario files shipped in scenarios/."""
    return sorted(
        str(p.relative_to(SCENARIO_ROOT).with_suffix(""))
        for p in SCENARIO_ROOT.glob("*/*.toml")
        if p.parent.name != STUDIES
    )


def resolve_scenario_path(scenario: str) -> Path:
    """A scenario argument -> an existing file: a path, or a built-in name."""
    path = Path(scenario)
    if path.is_file():
        return path.resolve()
    builtin = SCENARIO_ROOT / f"{scenario}.toml"
    if builtin.is_file():
        return builtin
    if path.suffix in (".toml", ".sumocfg") or path.parent != Path("."):
        raise ConfigError(f"scenario: file not found: {scenario}")
    raise ConfigError(
        f"scenario: unknown scenario {scenario!r}; give a .toml or .sumocfg path or one of: "
        + ", ".join(builtin_scenarios())
    )


def sumocfg_step_length_s(sumocfg: Path) -> float | None:
    """The <step-length value=...> of a SUMO configuration, if it sets one."""
    try:
        root = ElementTree.parse(sumocfg).getroot()
    except (ElementTree.ParseError, OSError) as exc:
        raise ConfigError(f"{sumocfg}: not a readable SUMO configuration ({exc})") from None
    node = root.find(".//step-length")
    if node is None or node.get("value") is None:
        return None
    try:
        return float(node.get("value"))
    except ValueError:
        raise ConfigError(f"{sumocfg}: step-length must be a number (got {node.get('value')!r})") from None


def read_toml(path: Path) -> dict:
    """A TOML file's table; a syntax or read error is a one-line ConfigError naming the file."""
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: TOML syntax error: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read ({exc})") from None


def load_scenario(scenario: str, overrides: list[str] = ()) -> tuple[ScenarioConfig, list[str]]:
    """Load and validate a scenario; returns the config and notes for the user (e.g. step length)."""
    path = resolve_scenario_path(scenario)
    notes: list[str] = []
    if path.suffix == ".sumocfg":
        data: dict = {"scenario": {"name": path.stem, "sumo_config": str(path)}}
        base = path.parent
    else:
        data = read_toml(path)
        base = path.parent
    for text in overrides:
        apply_override(data, *parse_override(text))
    try:
        config = ScenarioConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, ScenarioConfig, str(path))) from None
    sumocfg = config.scenario.sumo_config
    if not sumocfg.is_absolute():
        sumocfg = (base / sumocfg).resolve()
    if not sumocfg.is_file():
        raise ConfigError(f"scenario.sumo_config: file not found: {sumocfg}")
    config.scenario.sumo_config = sumocfg
    notes += _reconcile_step_length(config, data, path)
    if path.suffix == ".sumocfg":
        notes += _duration_from_sumocfg(config, data)
    return config, notes


def _duration_from_sumocfg(config: ScenarioConfig, data: dict) -> list[str]:
    """A bare .sumocfg with an <end> runs from its <begin> to its <end>, as `sumo -c` would, unless the
    user chose simulation.duration_s."""
    sumocfg = config.scenario.sumo_config
    end_s = configured_time_s(sumocfg, "end")
    if "duration_s" in data.get("simulation", {}) or end_s is None or end_s < 0:
        return []
    begin_s = configured_time_s(sumocfg, "begin") or 0.0
    if end_s <= begin_s:
        raise ConfigError(f"{sumocfg.name}: <end> ({end_s:g} s) must be after <begin> ({begin_s:g} s)")
    config.simulation.duration_s = end_s - begin_s
    return [f"duration: {end_s - begin_s:g} s from {sumocfg.name} (<begin> {begin_s:g} s, <end> {end_s:g} s)"]


def _reconcile_step_length(config: ScenarioConfig, data: dict, path: Path) -> list[str]:
    """Choose the step length when the scenario and its .sumocfg disagree, and say which one."""
    cfg_step_s = sumocfg_step_length_s(config.scenario.sumo_config)
    chosen_by_user = "step_length_s" in data.get("simulation", {})
    if cfg_step_s is None or abs(cfg_step_s - config.simulation.step_length_s) < 1e-12:
        return []
    if chosen_by_user:
        return [
            f"step length: {config.simulation.step_length_s:g} s from {path.name} "
            f"(the SUMO configuration says {cfg_step_s:g} s)"
        ]
    config.simulation.step_length_s = cfg_step_s
    return [
        f"step length: {cfg_step_s:g} s from {config.scenario.sumo_config.name} "
        f"(desim's default is {DEFAULT_STEP_LENGTH_S:g} s; override with --set simulation.step_length_s=...)"
    ]
