"""A budget TOML file (`desim latency BUDGET.toml`), checked by pydantic; errors are one-line ConfigErrors.

[budget]
interactions = 5000        # draws per hop (thesis 6.3: Table 5 is over 5,000 interactions)
deadline_s = 0.1           # share_over_deadline counts end-to-end delays > deadline_s
seed = 1
preset = "thesis_table5"   # or "none"
source = "rsu"             # paths: every simple path source -> sink (preset defaults shown)
sink = "host_remote"

[[hop]]                    # replaces the preset hop of the same name, or adds a new one
name = "host_cloud"
from = "host"              # optional when overriding a preset hop (keeps its endpoints)
to = "cloud_a"
latency = { type = "lognormal_latency", median_s = 0.05, sigma = 0.4 }

[[path]]                   # optional: explicit paths instead of every source -> sink path
name = "cloud"
nodes = ["rsu", "obu", "host", "cloud_a", "cloud_b", "host_remote"]
"""

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from analysis.latency.budget import DEADLINE_S, PRESETS, Budget, Hop, make_budget
from desim.config import ModelSpec, format_validation_error, read_toml
from desim.errors import ConfigError
from desim.net.cellular import INTERACTIONS


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class BudgetSection(_Section):
    interactions: int = Field(INTERACTIONS, gt=0, le=10_000_000)
    deadline_s: float = Field(DEADLINE_S, gt=0.0)
    seed: int = Field(1, ge=0, lt=2**32)
    preset: Literal["thesis_table5", "none"] = "thesis_table5"
    source: str | None = None
    sink: str | None = None


class HopEntry(_Section):
    name: str = Field(min_length=1)
    from_: str | None = Field(None, alias="from", min_length=1)
    to: str | None = Field(None, min_length=1)
    latency: ModelSpec

    @field_validator("latency", mode="before")
    @classmethod
    def _latency_kind(cls, value):
        import radio_models

        allowed = radio_models.available("latency")
        kind = value.get("type") if isinstance(value, dict) else getattr(value, "type", None)
        if isinstance(kind, str) and kind not in allowed:
            raise ValueError(f"unknown latency model {kind!r}; allowed: {', '.join(allowed)}")
        return value


class PathEntry(_Section):
    name: str = Field(min_length=1)
    nodes: list[str] = Field(min_length=2)


class BudgetFile(_Section):
    budget: BudgetSection = BudgetSection()
    hop: list[HopEntry] = []
    path: list[PathEntry] = []


def budget_from_toml(path) -> Budget:
    """Read and check a budget TOML (format in the module docstring); errors are one-line ConfigErrors."""
    path = Path(path)
    data = read_toml(path)
    try:
        cfg = BudgetFile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, BudgetFile, str(path))) from None
    try:
        return _budget_from_file(cfg, str(path))
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def _budget_from_file(cfg: BudgetFile, origin: str) -> Budget:
    b = cfg.budget
    source, sink = b.source, b.sink
    hops: dict[str, Hop] = {}
    if b.preset != "none":
        preset_hops, preset_source, preset_sink = PRESETS[b.preset]
        hops = {h.name: h for h in preset_hops()}
        source = source if source is not None else preset_source
        sink = sink if sink is not None else preset_sink
    seen: set[str] = set()
    for i, entry in enumerate(cfg.hop):
        if entry.name in seen:
            raise ConfigError(f"hop[{i}].name: {entry.name!r} is used twice")
        seen.add(entry.name)
        base = hops.get(entry.name)
        if base is None and (entry.from_ is None or entry.to is None):
            missing = "from" if entry.from_ is None else "to"
            preset_names = ", ".join(hops) or "(no preset)"
            raise ConfigError(
                f"hop[{i}].{missing}: required for a new hop (hops of the preset: {preset_names})"
            )
        hops[entry.name] = Hop(
            entry.name,
            entry.from_ if entry.from_ is not None else base.src,
            entry.to if entry.to is not None else base.dst,
            entry.latency,
            "toml",
            None,
        )
    paths = None
    if cfg.path:
        names = [p.name for p in cfg.path]
        dup = next((n for n in names if names.count(n) > 1), None)
        if dup is not None:
            raise ConfigError(f"path: name {dup!r} is used twice")
        paths = {p.name: p.nodes for p in cfg.path}
    return make_budget(
        list(hops.values()),
        paths,
        source,
        sink,
        interactions=b.interactions,
        deadline_s=b.deadline_s,
        seed=b.seed,
        origin=origin,
    )
