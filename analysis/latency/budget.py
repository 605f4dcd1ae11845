"""A latency budget: a directed graph whose edges are hops, each with a latency model, and the paths to
evaluate through it; the thesis 6.3 experiment (Table 5) as a preset."""

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from desim.config import ModelSpec
from desim.errors import ConfigError
from desim.net.cellular import INTERACTIONS, TABLE5_MAX_S, table5_model

DEADLINE_S = 0.1
"""Default deadline for safety messages: 100 ms (SAE J2945/1 BSM interval; thesis Table 5 DSRC max)."""
MAX_PATHS = 64
"""More simple paths than this between source and sink must be listed with [[path]]."""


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
    *,
    interactions: int = INTERACTIONS,
    deadline_s: float = DEADLINE_S,
    seed: int = 1,
    origin: str = "",
    recorded_totals_s: dict[str, np.ndarray] | None = None,
) -> Budget:
    """A checked budget: explicit `paths` (name -> nodes), else every simple path source -> sink."""
    _check_hops(hops)
    g = hop_graph(hops)
    known = ", ".join(g.nodes) or "(none)"
    for key, node in (("source", source), ("sink", sink)):
        if node is not None and node not in g:
            raise ConfigError(f"budget.{key}: unknown node {node!r}; nodes: {known}")
    if paths:
        resolved = {name: _checked_path(g, f"path[{i}]", p) for i, (name, p) in enumerate(paths.items())}
    else:
        resolved = _every_path(g, source, sink)
    return Budget(
        hops={h.name: h for h in hops},
        paths=resolved,
        interactions=int(interactions),
        deadline_s=float(deadline_s),
        seed=int(seed),
        origin=origin,
        recorded_totals_s=dict(recorded_totals_s or {}),
    )


def _check_hops(hops: list[Hop]) -> None:
    """Each hop has its own name, two different endpoints, and an edge no other hop has."""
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


def _every_path(g: nx.DiGraph, source: str | None, sink: str | None) -> dict[str, tuple[str, ...]]:
    """Every simple path source -> sink (shortest first), named by its nodes joined with ">"."""
    if source is None or sink is None:
        raise ConfigError("budget.source/budget.sink: required without [[path]] (or a preset)")
    found = sorted(nx.all_simple_paths(g, source, sink), key=lambda p: (len(p), p))
    if not found:
        known = ", ".join(g.nodes) or "(none)"
        raise ConfigError(f"budget: no path from {source!r} to {sink!r}; nodes: {known}")
    if len(found) > MAX_PATHS:
        raise ConfigError(f"budget: more than {MAX_PATHS} paths from {source!r} to {sink!r}; list [[path]]")
    return {">".join(p): tuple(p) for p in found}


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
