"""A budget from a run folder's recorded hops (`desim latency RUN_DIR`): each recorded hop becomes an
`empirical` model of its recorded delays, and the recorded per-interaction totals are kept beside it.

latency.parquet is required (without it there is nothing to budget); messages.parquet only to select a
message class (`cls`). A hop the latency table lacks (per-receiver hops of a run recorded with
output.receptions "none") comes from latency_histograms (analysis.latency.from_histograms); the
recorded totals of its path are then omitted. Either, when present, must be a readable table with the
columns listed here (analysis.run_files.read_table), else a one-line ConfigError names it.
"""

from pathlib import Path

import numpy as np

from analysis.latency.budget import DEADLINE_S, Budget, Hop, make_budget
from analysis.latency.from_histograms import missing_hop_rows
from analysis.run_files import read_table
from desim.config import ModelSpec
from desim.errors import ConfigError
from desim.net.cellular import INTERACTIONS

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
LATENCY_COLUMNS = ["msg_id", "path", "receiver", "hop", "latency_s"]
CLASS_COLUMNS = ["msg_id", "cls"]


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

    run_dir = Path(run_dir)
    file = run_dir / "latency.parquet"
    df = read_table(run_dir, "latency", LATENCY_COLUMNS, all_columns=True)
    if df is None:
        raise ConfigError(f"{run_dir}: no latency.parquet (not a run folder?)")
    if cls is not None:
        df = df[df["msg_id"].isin(_msg_ids_of_class(run_dir, cls))]
    df = df[np.isfinite(df["latency_s"].to_numpy(dtype=float))]
    df = pd.concat([df, missing_hop_rows(run_dir, cls, df)], ignore_index=True)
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
        if not (rows["msg_id"] < 0).any():  # totals only where every hop is a recorded row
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
    messages = read_table(run_dir, "messages", CLASS_COLUMNS)
    if messages is None:
        raise ConfigError(f"{run_dir}: no messages.parquet to select cls {cls!r}")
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
