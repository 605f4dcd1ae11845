"""The report's reads of one run's Parquet tables: only the columns a section needs.

Every table here is optional: a run folder without it (e.g. only summary.json) still gets a report,
whose sections that need the table say "not available in this run". A table that is present but
unreadable, or lacks a column listed here, is a ConfigError (analysis.run_files.read_table).

    messages.parquet    Radio (PDR, latency quantiles), Latency CDFs, the snapshot's senders
    latency.parquet     Latency CDFs per hop
    detections.parquet  Interaction sensitivity, FN success over time, Snapshot
    positions.parquet   Snapshot as a top view (without it: a range view)
    vehicles.parquet    Snapshot: vehicle sizes (without it: DEFAULT_SIZE_M)
"""

from pathlib import Path

import pandas as pd

from analysis.run_files import read_table

RX_COLUMNS = [
    "cls",
    "path",
    "channel",
    "sender",
    "receiver",
    "t_start_s",
    "t_arrival_s",
    "distance_m",
    "outcome",
    "latency_s",
    "relay",
]
TX_COLUMNS = ["msg_id", "channel", "relay"]
HOP_COLUMNS = ["msg_id", "path", "hop", "latency_s"]
DETECTION_COLUMNS = [
    "t_s",
    "av",
    "target",
    "distance_m",
    "occluded",
    "kind",
    "decision",
    "interaction_size",
    "verdict",
]
"""What the sections read of an FN event; `seen_by_avs` is used where recorded."""
POSITION_COLUMNS = ["t_s", "vehicle_id", "x_m", "y_m", "heading_rad"]
SIZE_COLUMNS = ["vehicle_id", "length_m", "width_m"]
DEFAULT_SIZE_M = {"length_m": 5.0, "width_m": 1.8}
"""A vehicle without a recorded size is drawn as SUMO's default passenger car (5 m x 1.8 m)."""


def read_receptions(folder: str | Path) -> pd.DataFrame | None:
    """Candidate receptions of direct transmissions (messages rows event "rx", relay "")."""
    rx = read_table(folder, "messages", RX_COLUMNS, filters=[("event", "=", "rx")])
    if rx is None:
        return None
    return rx[rx["relay"].fillna("") == ""].reset_index(drop=True)


def read_transmissions(folder: str | Path) -> pd.DataFrame | None:
    """msg_id, channel, relay of every transmission (messages rows event "tx")."""
    return read_table(folder, "messages", TX_COLUMNS, filters=[("event", "=", "tx")])


def read_hops(folder: str | Path) -> pd.DataFrame | None:
    """The latency table: one row per recorded hop of a message (msg_id, path, hop, latency_s)."""
    return read_table(folder, "latency", HOP_COLUMNS)


def read_detections(folder: str | Path) -> pd.DataFrame | None:
    """Every graded FN event, all recorded columns (at least DETECTION_COLUMNS)."""
    return read_table(folder, "detections", DETECTION_COLUMNS, all_columns=True)


def read_positions(folder: str | Path) -> pd.DataFrame | None:
    return read_table(folder, "positions", POSITION_COLUMNS)


def read_sizes(folder: str | Path) -> pd.DataFrame | None:
    return read_table(folder, "vehicles", SIZE_COLUMNS)
