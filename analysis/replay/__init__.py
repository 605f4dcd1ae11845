"""`desim view RUN_DIR`: a self-contained HTML replay of a run (data embedded, no network access)."""

from analysis.replay.page import write_view

__all__ = ["write_view"]
