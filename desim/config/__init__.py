"""Scenario configuration: TOML (or a bare .sumocfg) -> validated pydantic models.

Every error becomes one ConfigError line naming the field or file and what is allowed.

    section     building blocks: Section (extra keys forbidden), ModelSpec (a plug-in by name), Zone
    scenario    what is simulated (SUMO, demand, roles, schedules, truth, output) and ScenarioConfig
    radio       DSRC channels, cellular/cloud path, RSUs, split-level router
    av          perception, cooperative fusion, control of the AVs
    overrides   `--set dotted.key=value`
    validation  a pydantic error as one line
    loading     scenario file or built-in name -> ScenarioConfig, step length reconciled with SUMO
"""

from desim.config.av import ControlSection, FusionSection, PerceptionSection
from desim.config.loading import (
    SCENARIO_ROOT,
    STUDIES,
    builtin_scenarios,
    load_scenario,
    read_toml,
    resolve_scenario_path,
    sumocfg_step_length_s,
)
from desim.config.overrides import apply_override, parse_override
from desim.config.radio import (
    CellularSection,
    ChannelSection,
    Policy,
    RadioSection,
    RouterSection,
    RsuSection,
    ServiceChannelSection,
)
from desim.config.scenario import (
    DEFAULT_STEP_LENGTH_S,
    DemandSection,
    OutputSection,
    RolesSection,
    ScenarioConfig,
    ScenarioSection,
    SchedulesSection,
    SimulationSection,
    SumoSection,
    TrafficSection,
    TruthSection,
)
from desim.config.section import ModelSpec, Section, Zone
from desim.config.validation import format_validation_error, model_at

__all__ = [
    "DEFAULT_STEP_LENGTH_S",
    "SCENARIO_ROOT",
    "STUDIES",
    "CellularSection",
    "ChannelSection",
    "ControlSection",
    "DemandSection",
    "FusionSection",
    "ModelSpec",
    "OutputSection",
    "PerceptionSection",
    "Policy",
    "RadioSection",
    "RolesSection",
    "RouterSection",
    "RsuSection",
    "ScenarioConfig",
    "ScenarioSection",
    "SchedulesSection",
    "Section",
    "ServiceChannelSection",
    "SimulationSection",
    "SumoSection",
    "TrafficSection",
    "TruthSection",
    "Zone",
    "apply_override",
    "builtin_scenarios",
    "format_validation_error",
    "load_scenario",
    "model_at",
    "parse_override",
    "read_toml",
    "resolve_scenario_path",
    "sumocfg_step_length_s",
]
