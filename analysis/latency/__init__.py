"""Latency budgets (`desim latency BUDGET.toml | RUN_DIR`): where the milliseconds go on each path.

A budget is a directed graph (networkx) whose edges are hops, each with a latency model
(radio_models, kind "latency"). For every path from source to sink, N interactions (default
5,000, thesis 6.3) are drawn: each hop draws N independent delays from its own named random stream,
and a path's end-to-end delay of interaction i is the sum of its hops' i-th draws (a hop shared by
several paths contributes the same draw to each). Reported: a per-hop table like the thesis's
Table 5 (p50, p95, p99, max, mean), per path the same quantiles, the share of interactions over a
deadline (default 100 ms for safety messages) and the dominant hop (largest mean contribution).

    budget.py       the graph (Hop, Budget, make_budget) and the thesis Table 5 preset
    budget_file.py  a budget TOML file (its format is in that module's docstring)
    from_run.py     a budget from a run folder's recorded hops (latency.parquet)
    load.py         `load_budget`: a TOML file or a run folder
    sampling.py     `sample_hops`, `analyse`: quantiles, deadline shares, dominant hops
    output.py       hops.csv, paths.csv, the figures (plots.py), the printed tables
"""

from analysis.latency.budget import (
    DEADLINE_S,
    MAX_PATHS,
    PRESETS,
    Budget,
    Hop,
    make_budget,
    thesis_table5_hops,
)
from analysis.latency.budget_file import budget_from_toml
from analysis.latency.from_run import budget_from_run
from analysis.latency.load import load_budget
from analysis.latency.output import HOP_COLUMNS, PATH_COLUMNS, format_latency_table, write_latency_report
from analysis.latency.sampling import QUANTILES, analyse, sample_hops

__all__ = [
    "DEADLINE_S",
    "HOP_COLUMNS",
    "MAX_PATHS",
    "PATH_COLUMNS",
    "PRESETS",
    "QUANTILES",
    "Budget",
    "Hop",
    "analyse",
    "budget_from_run",
    "budget_from_toml",
    "format_latency_table",
    "load_budget",
    "make_budget",
    "sample_hops",
    "thesis_table5_hops",
    "write_latency_report",
]
