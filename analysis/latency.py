"""Latency budgets (`desim latency BUDGET.toml | RUN_DIR`): where the milliseconds go on each path.

A budget is a directed graph (networkx) whose edges are hops, each with a latency model
(radio_models, kind "latency"). For every path from source to sink, N interactions (default
5,000, thesis 6.3) are drawn: each hop draws N independent delays from its own named random stream,
and a path's end-to-end delay of interaction i is the sum of its hops' i-th draws (a hop shared by
several paths contributes the same draw to each). Reported: a per-hop table like the thesis's
Table 5 (p50, p95, p99, max, mean), per path the same quantiles, the share of interactions over a
deadline (default 100 ms for safety messages) and the dominant hop (largest mean contribution).

Budget TOML:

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

A run folder gives a budget too (`budget_from_run`): each recorded hop becomes an `empirical`
model of its recorded delays, and the recorded per-interaction totals are reported beside the
independent-draw estimate.
"""

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import networkx as nx
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from analysis.plotting import new_figure, save_figure
from desim.config import ModelSpec, format_validation_error, read_toml
from desim.errors import ConfigError
from desim.kernel.rng import RngStreams
from desim.net.cellular import INTERACTIONS, TABLE5_MAX_S, table5_model

DEADLINE_S = 0.1
"""Default deadline for safety messages: 100 ms (SAE J2945/1 BSM interval; thesis Table 5 DSRC max)."""
QUANTILES = {"p50_ms": 0.5, "p95_ms": 0.95, "p99_ms": 0.99}
MAX_PATHS = 64
"""More simple paths than this between source and sink must be listed with [[path]]."""
HOP_COLUMNS = (
    "hop",
    "from",
    "to",
    "model",
    "origin",
    "n_samples",
    "p50_ms",
    "p95_ms",
    "p99_ms",
    "max_ms",
    "mean_ms",
    "reference_max_ms",
)
PATH_COLUMNS = (
    "path",
    "nodes",
    "hops",
    "p50_ms",
    "p95_ms",
    "p99_ms",
    "max_ms",
    "mean_ms",
    "deadline_ms",
    "share_over_deadline",
    "dominant_hop",
    "dominant_share",
    "recorded_n",
    "recorded_p50_ms",
    "recorded_p99_ms",
    "recorded_max_ms",
    "recorded_share_over_deadline",
)


# -- the budget ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Hop:
    """One edge of the budget graph: `src` -> `dst` with a latency model."""

    name: str
    src: str
    dst: str
    latency: ModelSpec
    origin: str = "toml"
    """Where the model comes from: "preset", "toml" or "run"."""
    reference_max_s: float | None = None
    """A published maximum to compare with (thesis Table 5 for the preset hops)."""


@dataclass
class Budget:
    """Hops (a graph), the paths to evaluate, and how to sample them."""

    hops: dict[str, Hop]
    paths: dict[str, tuple[str, ...]]
    interactions: int = INTERACTIONS
    deadline_s: float = DEADLINE_S
    seed: int = 1
    origin: str = ""
    recorded_totals_s: dict[str, np.ndarray] = field(default_factory=dict)
    """Per path, end-to-end delays recorded in a run (sum of each interaction's hops)."""

    def graph(self) -> nx.DiGraph:
        return hop_graph(self.hops.values())

    def path_hops(self, path: str) -> list[str]:
        """Hop names along a path, in order."""
        g = self.graph()
        nodes = self.paths[path]
        return [g.edges[a, b]["hop"] for a, b in zip(nodes[:-1], nodes[1:], strict=True)]


def hop_graph(hops) -> nx.DiGraph:
    g = nx.DiGraph()
    for hop in hops:
        g.add_edge(hop.src, hop.dst, hop=hop.name)
    return g


def thesis_table5_hops() -> list[Hop]:
    """The thesis 6.3 experiment (Table 5) as a graph, plus a V2V DSRC relay and a single-cloud path.

    RSU -(DSRC)-> OBU -> host (ROS) -> cloud A -> cloud B -> remote host, with Table 5's reconstructed
    models (desim.net.cellular.table5_model). Added, so that paths can be compared: a V2V DSRC hop
    OBU -> remote OBU with the Table 5 DSRC RSU-OBU model (one DSRC broadcast hop; the thesis measured
    only RSU -> OBU) and its OBU -> host hand-over (Table 5 OBU-ROS), and a same-cloud downlink
    cloud A -> remote host with the Table 5 cloud-ROS model (desim's cellular path without two_clouds).
    """
    rows = [
        ("dsrc_rsu_obu", "rsu", "obu", "rsu_obu"),
        ("obu_host", "obu", "host", "host"),
        ("host_cloud", "host", "cloud_a", "uplink"),
        ("cloud_cloud", "cloud_a", "cloud_b", "cloud_to_cloud"),
        ("cloud_host", "cloud_b", "host_remote", "downlink"),
        ("dsrc_v2v", "obu", "obu_remote", "rsu_obu"),
        ("obu_host_remote", "obu_remote", "host_remote", "host"),
        ("cloud_a_host", "cloud_a", "host_remote", "downlink"),
    ]
    return [Hop(name, src, dst, table5_model(t5), "preset", TABLE5_MAX_S[t5]) for name, src, dst, t5 in rows]


PRESETS = {"thesis_table5": (thesis_table5_hops, "rsu", "host_remote")}
"""Preset name -> (hops, default source, default sink)."""


def make_budget(
    hops: list[Hop],
    paths: dict[str, list[str]] | None = None,
    source: str | None = None,
    sink: str | None = None,
    interactions: int = INTERACTIONS,
    deadline_s: float = DEADLINE_S,
    seed: int = 1,
    origin: str = "",
    recorded_totals_s: dict[str, np.ndarray] | None = None,
) -> Budget:
    """A checked budget: explicit `paths` (name -> nodes), else every simple path source -> sink."""
    names = [h.name for h in hops]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise ConfigError(f"hop: name {dup!r} is used twice")
    for hop in hops:
        if hop.src == hop.dst:
            raise ConfigError(f"hop {hop.name!r}: from and to are the same node {hop.src!r}")
    edges: dict[tuple[str, str], str] = {}
    for hop in hops:
        other = edges.setdefault((hop.src, hop.dst), hop.name)
        if other != hop.name:
            raise ConfigError(
                f"hop {hop.name!r}: edge {hop.src} -> {hop.dst} is already hop {other!r}; "
                f"name it {other!r} to override it"
            )
    g = hop_graph(hops)
    known = ", ".join(g.nodes) or "(none)"
    for key, node in (("source", source), ("sink", sink)):
        if node is not None and node not in g:
            raise ConfigError(f"budget.{key}: unknown node {node!r}; nodes: {known}")
    resolved: dict[str, tuple[str, ...]] = {}
    if paths:
        for i, (name, nodes) in enumerate(paths.items()):
            resolved[name] = _checked_path(g, f"path[{i}]", nodes)
    else:
        if source is None or sink is None:
            raise ConfigError("budget.source/budget.sink: required without [[path]] (or a preset)")
        found = sorted(nx.all_simple_paths(g, source, sink), key=lambda p: (len(p), p))
        if not found:
            raise ConfigError(f"budget: no path from {source!r} to {sink!r}; nodes: {known}")
        if len(found) > MAX_PATHS:
            raise ConfigError(
                f"budget: more than {MAX_PATHS} paths from {source!r} to {sink!r}; list [[path]]"
            )
        resolved = {">".join(p): tuple(p) for p in found}
    return Budget(
        hops={h.name: h for h in hops},
        paths=resolved,
        interactions=int(interactions),
        deadline_s=float(deadline_s),
        seed=int(seed),
        origin=origin,
        recorded_totals_s=dict(recorded_totals_s or {}),
    )


def _checked_path(g: nx.DiGraph, where: str, nodes) -> tuple[str, ...]:
    nodes = tuple(nodes)
    if len(nodes) < 2:
        raise ConfigError(f"{where}.nodes: needs at least 2 nodes (got {list(nodes)!r})")
    for node in nodes:
        if node not in g:
            raise ConfigError(f"{where}.nodes: unknown node {node!r}; nodes: {', '.join(g.nodes)}")
    if len(set(nodes)) != len(nodes):
        raise ConfigError(f"{where}.nodes: a node repeats (got {list(nodes)!r}); a path visits each once")
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        if not g.has_edge(a, b):
            raise ConfigError(
                f"{where}.nodes: no hop {a} -> {b}; hops from {a}: {', '.join(g.successors(a))}"
            )
    return nodes


# -- budget TOML ----------------------------------------------------------------------------------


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


# -- budget from a run folder ---------------------------------------------------------------------

RUN_HOPS = {
    "dsrc": (
        ("access", "dsrc_tx_start"),
        ("airtime", "dsrc_tx_end"),
        ("propagation", "dsrc_obu_rx"),
        ("host", "host_rx"),
    ),
    "cellular": (
        ("uplink", "cloud_a"),
        ("cloud", "cloud_a_out"),
        ("cloud_to_cloud", "cloud_b"),
        ("downlink", "cellular_obu_rx"),
        ("host", "host_rx"),
    ),
}
"""Recorded hops of each path in order (desim.net.records), and the node each one reaches."""
RUN_SOURCE, RUN_SINK = "obu_tx", "rx"
"""A run budget's paths go from the sender's OBU to the receiver after the last recorded hop."""


def budget_from_run(
    run_dir,
    cls: str | None = None,
    interactions: int = INTERACTIONS,
    deadline_s: float = DEADLINE_S,
    seed: int = 1,
) -> Budget:
    """A budget from a run folder's latency.parquet: one `empirical` hop per recorded (path, hop).

    Paths "dsrc" (access -> airtime -> propagation -> host) and "cellular" (uplink -> cloud ->
    cloud_to_cloud -> downlink -> host); hops without samples are skipped. `cls` keeps one message
    class (bsm, superframe), looked up in messages.parquet. Recorded totals: per delivered
    (msg_id, receiver), its own hops plus the msg_id's shared hops (receiver ""); a path with shared
    hops only counts one interaction per msg_id (an RSU rebroadcast adds its hops to the same msg_id).
    """
    import pandas as pd
    import pyarrow.parquet as pq

    run_dir = Path(run_dir)
    file = run_dir / "latency.parquet"
    if not file.is_file():
        raise ConfigError(f"{run_dir}: no latency.parquet (not a run folder?)")
    df = pq.read_table(file).to_pandas()
    missing = {"msg_id", "path", "receiver", "hop", "latency_s"} - set(df.columns)
    if missing:
        raise ConfigError(f"{file}: missing columns {', '.join(sorted(missing))}")
    if cls is not None:
        df = df[df["msg_id"].isin(_msg_ids_of_class(run_dir, cls))]
    df = df[np.isfinite(df["latency_s"].to_numpy(dtype=float))].copy()
    df["latency_s"] = np.maximum(df["latency_s"].to_numpy(dtype=float), 0.0)
    df["receiver"] = df["receiver"].fillna("")
    hops: list[Hop] = []
    paths: dict[str, list[str]] = {}
    totals: dict[str, np.ndarray] = {}
    for path, rows in df.groupby("path", sort=False):
        order = [h for h, _ in RUN_HOPS.get(path, ())]
        order += [h for h in pd.unique(rows["hop"]) if h not in order]
        present = [h for h in order if (rows["hop"] == h).any()]
        if not present:
            continue
        ends = dict(RUN_HOPS.get(path, ()))
        nodes = [RUN_SOURCE] + [ends.get(h, f"{path}_after_{h}") for h in present[:-1]] + [RUN_SINK]
        for hop, src, dst in zip(present, nodes[:-1], nodes[1:], strict=True):
            samples = rows.loc[rows["hop"] == hop, "latency_s"].to_numpy(dtype=float)
            spec = ModelSpec(type="empirical", samples_s=samples.tolist())
            hops.append(Hop(f"{path}_{hop}", src, dst, spec, "run", None))
        paths[path] = nodes
        totals[path] = _recorded_totals(rows)
    if not hops:
        raise ConfigError(f"{file}: no recorded hop latencies" + (f" for cls {cls!r}" if cls else ""))
    return make_budget(
        hops,
        paths,
        interactions=interactions,
        deadline_s=deadline_s,
        seed=seed,
        origin=str(run_dir),
        recorded_totals_s=totals,
    )


def _msg_ids_of_class(run_dir: Path, cls: str) -> np.ndarray:
    import pyarrow.parquet as pq

    file = run_dir / "messages.parquet"
    if not file.is_file():
        raise ConfigError(f"{run_dir}: no messages.parquet to select cls {cls!r}")
    messages = pq.read_table(file, columns=["msg_id", "cls"]).to_pandas()
    classes = sorted(messages["cls"].dropna().unique())
    if cls not in classes:
        raise ConfigError(f"cls: {cls!r} is not in the run; classes: {', '.join(classes) or '(none)'}")
    return messages.loc[messages["cls"] == cls, "msg_id"].unique()


def _recorded_totals(rows) -> np.ndarray:
    shared_rows = rows[rows["receiver"] == ""]
    own_rows = rows[rows["receiver"] != ""]
    shared = shared_rows.groupby("msg_id")["latency_s"].sum()
    if own_rows.empty:
        return shared.to_numpy(dtype=float)
    own = own_rows.groupby(["msg_id", "receiver"])["latency_s"].sum()
    add = shared.reindex(own.index.get_level_values("msg_id")).fillna(0.0).to_numpy(dtype=float)
    return own.to_numpy(dtype=float) + add


def load_budget(target, **kwargs) -> Budget:
    """A budget from a TOML file or a run folder (`desim latency BUDGET.toml | RUN_DIR`)."""
    target = Path(target)
    if target.is_dir():
        return budget_from_run(target, **kwargs)
    if not target.is_file():
        raise ConfigError(f"{target}: no such budget file or run folder")
    return budget_from_toml(target)


# -- analysis -------------------------------------------------------------------------------------


def _stats_ms(values_s: np.ndarray) -> dict[str, float]:
    q = np.quantile(values_s, list(QUANTILES.values()))
    out = {k: float(v) * 1e3 for k, v in zip(QUANTILES, q, strict=True)}
    out["max_ms"] = float(values_s.max()) * 1e3
    out["mean_ms"] = float(values_s.mean()) * 1e3
    return out


def sample_hops(budget: Budget) -> dict[str, np.ndarray]:
    """N independent draws per hop, each hop from its own stream "latency.<hop>" of the seed."""
    streams = RngStreams(budget.seed)
    samples = {}
    for name, hop in budget.hops.items():
        values = np.asarray(
            hop.latency.build().sample_s(budget.interactions, streams.fresh(f"latency.{name}"))
        )
        samples[name] = values.astype(float).reshape(budget.interactions)
    return samples


def analyse(budget: Budget) -> dict:
    """Sample the budget: per-hop rows, per-path rows, and the arrays the report plots.

    Returns {"interactions", "deadline_s", "seed", "origin", "hops": [row], "paths": [row],
    "hop_samples_s": {hop: (N,)}, "path_totals_s": {path: (N,)},
    "contributions_ms": {path: {hop: mean ms}}, "recorded_totals_s": {path: array}}.
    Hop row: hop, from, to, model, origin, n_samples, p50/p95/p99/max/mean_ms, reference_max_ms.
    Path row: path, nodes, hops, p50/p95/p99/max/mean_ms, deadline_ms, share_over_deadline (delays >
    deadline), dominant_hop and its dominant_share of the mean, and recorded_* from a run (else None).
    """
    samples = sample_hops(budget)
    hop_rows = []
    for name, hop in budget.hops.items():
        params = hop.latency.params
        hop_rows.append(
            {
                "hop": name,
                "from": hop.src,
                "to": hop.dst,
                "model": hop.latency.type,
                "origin": hop.origin,
                "n_samples": len(params["samples_s"]) if hop.latency.type == "empirical" else None,
                **_stats_ms(samples[name]),
                "reference_max_ms": None if hop.reference_max_s is None else hop.reference_max_s * 1e3,
            }
        )
    path_rows, totals, contributions = [], {}, {}
    for path, nodes in budget.paths.items():
        names = budget.path_hops(path)
        total = np.sum([samples[h] for h in names], axis=0)
        totals[path] = total
        means = {h: float(samples[h].mean()) * 1e3 for h in names}
        contributions[path] = means
        dominant = max(names, key=lambda h: means[h])
        row = {
            "path": path,
            "nodes": list(nodes),
            "hops": names,
            **_stats_ms(total),
            "deadline_ms": budget.deadline_s * 1e3,
            "share_over_deadline": float(np.mean(total > budget.deadline_s)),
            "dominant_hop": dominant,
            "dominant_share": means[dominant] / sum(means.values()) if sum(means.values()) > 0 else None,
            **_recorded_stats(budget.recorded_totals_s.get(path), budget.deadline_s),
        }
        path_rows.append(row)
    return {
        "interactions": budget.interactions,
        "deadline_s": budget.deadline_s,
        "seed": budget.seed,
        "origin": budget.origin,
        "hops": hop_rows,
        "paths": path_rows,
        "hop_samples_s": samples,
        "path_totals_s": totals,
        "contributions_ms": contributions,
        "recorded_totals_s": dict(budget.recorded_totals_s),
    }


def _recorded_stats(values_s, deadline_s: float) -> dict:
    if values_s is None or len(values_s) == 0:
        keys = ("recorded_n", "recorded_p50_ms", "recorded_p99_ms", "recorded_max_ms")
        return {**dict.fromkeys(keys), "recorded_share_over_deadline": None}
    values_s = np.asarray(values_s, dtype=float)
    return {
        "recorded_n": int(values_s.size),
        "recorded_p50_ms": float(np.quantile(values_s, 0.5)) * 1e3,
        "recorded_p99_ms": float(np.quantile(values_s, 0.99)) * 1e3,
        "recorded_max_ms": float(values_s.max()) * 1e3,
        "recorded_share_over_deadline": float(np.mean(values_s > deadline_s)),
    }


# -- report ---------------------------------------------------------------------------------------


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list | tuple):
        return ">".join(value)
    return str(value)


def _write_csv(path: Path, columns, rows) -> None:
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row[c]) for c in columns])


def write_latency_report(result: dict, out_dir) -> dict[str, Path]:
    """Write hops.csv, paths.csv, latency_cdf.png and latency_stack.png; return {file name: path}."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {
        name: out_dir / name for name in ("hops.csv", "paths.csv", "latency_cdf.png", "latency_stack.png")
    }
    _write_csv(paths["hops.csv"], HOP_COLUMNS, result["hops"])
    _write_csv(paths["paths.csv"], PATH_COLUMNS, result["paths"])
    _plot_cdf(paths["latency_cdf.png"], result)
    _plot_stack(paths["latency_stack.png"], result)
    return paths


def format_latency_table(result: dict) -> str:
    """Plain-text per-hop and per-path tables (what `desim latency` prints)."""
    lines = [f"{'hop':<26}{'p50 ms':>9}{'p95 ms':>9}{'p99 ms':>9}{'max ms':>9}{'mean ms':>9}{'ref max':>9}"]
    for r in result["hops"]:
        ref = "" if r["reference_max_ms"] is None else f"{r['reference_max_ms']:.0f}"
        lines.append(
            f"{r['hop']:<26}{r['p50_ms']:>9.1f}{r['p95_ms']:>9.1f}{r['p99_ms']:>9.1f}"
            f"{r['max_ms']:>9.1f}{r['mean_ms']:>9.1f}{ref:>9}"
        )
    deadline_ms = result["deadline_s"] * 1e3
    lines.append("")
    lines.append(f"{'path':<46}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}{f'>{deadline_ms:g}ms':>9}  dominant")
    for r in result["paths"]:
        lines.append(
            f"{r['path']:<46}{r['p50_ms']:>9.1f}{r['p99_ms']:>9.1f}{r['max_ms']:>9.1f}"
            f"{r['share_over_deadline']:>9.3f}  {r['dominant_hop']}"
        )
    return "\n".join(lines)


def _plot_cdf(path: Path, result: dict) -> None:
    fig = new_figure(9.0, 5.5)
    ax = fig.subplots()
    for i, (name, total) in enumerate(result["path_totals_s"].items()):
        x = np.sort(total) * 1e3
        y = np.arange(1, x.size + 1) / x.size
        ax.step(x, y, where="post", color=f"C{i % 10}", label=f"{name} (model, N={x.size})")
        recorded = result["recorded_totals_s"].get(name)
        if recorded is not None and len(recorded):
            xr = np.sort(np.asarray(recorded)) * 1e3
            yr = np.arange(1, xr.size + 1) / xr.size
            ax.step(xr, yr, where="post", color=f"C{i % 10}", ls="--", label=f"{name} (recorded)")
    deadline_ms = result["deadline_s"] * 1e3
    ax.axvline(deadline_ms, color="k", ls=":", label=f"deadline {deadline_ms:g} ms")
    ax.set_xlabel("end-to-end latency (ms)")
    ax.set_ylabel("share of interactions")
    ax.set_ylim(0.0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("End-to-end latency per path")
    save_figure(fig, path)


def _plot_stack(path: Path, result: dict) -> None:
    from matplotlib import colormaps

    contributions = result["contributions_ms"]
    hop_names = list(dict.fromkeys(h for c in contributions.values() for h in c))
    fig = new_figure(10.0, 1.2 + 0.6 * max(len(contributions), 1))
    ax = fig.subplots()
    cmap = colormaps["tab20"]
    colors = {h: cmap(i % 20) for i, h in enumerate(hop_names)}
    labelled: set[str] = set()
    for y, means in enumerate(contributions.values()):
        left = 0.0
        for hop, mean_ms in means.items():
            label = hop if hop not in labelled else None
            labelled.add(hop)
            ax.barh(y, mean_ms, left=left, color=colors[hop], edgecolor="white", label=label)
            left += mean_ms
    deadline_ms = result["deadline_s"] * 1e3
    ax.axvline(deadline_ms, color="k", ls=":", label=f"deadline {deadline_ms:g} ms")
    ax.set_yticks(range(len(contributions)), list(contributions), fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("mean contribution (ms)")
    ax.set_title("Mean latency contribution of each hop per path")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    save_figure(fig, path)
