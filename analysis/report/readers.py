"""Read one run's Parquet tables (only the columns a section needs); None where a table is missing."""

from pathlib import Path

import pyarrow.parquet as pq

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


def read_table(folder: str | Path, name: str, columns: list[str] | None = None, filters=None):
    """`<folder>/<name>.parquet` as a DataFrame (None if absent or lacking a column)."""
    path = Path(folder) / f"{name}.parquet"
    if not path.is_file():
        return None
    try:
        return pq.read_table(path, columns=columns, filters=filters).to_pandas()
    except (KeyError, ValueError, OSError):
        return None


def read_receptions(folder: str | Path):
    """Candidate receptions of direct transmissions (messages rows event "rx", relay "")."""
    rx = read_table(folder, "messages", RX_COLUMNS, filters=[("event", "=", "rx")])
    if rx is None:
        return None
    return rx[rx["relay"].fillna("") == ""].reset_index(drop=True)


def read_detections(folder: str | Path):
    return read_table(folder, "detections")
