"""The budget `desim latency TARGET` means: a budget TOML file or a run folder."""

from pathlib import Path

from analysis.latency.budget import Budget
from analysis.latency.budget_file import budget_from_toml
from analysis.latency.from_run import budget_from_run
from desim.errors import ConfigError


def load_budget(target, **kwargs) -> Budget:
    """A budget from a TOML file or a run folder (`desim latency BUDGET.toml | RUN_DIR`)."""
    target = Path(target)
    if target.is_dir():
        return budget_from_run(target, **kwargs)
    if not target.is_file():
        raise ConfigError(f"{target}: no such budget file or run folder")
    return budget_from_toml(target)
