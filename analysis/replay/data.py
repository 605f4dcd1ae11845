"""What `desim view` embeds in its page: the road network, vehicles over time, messages and FN events.

Everything comes from the run folder: the SUMO network named by the run's copy of the configuration
(sumo/input/*.sumocfg, read with sumolib), `vehicles` (roles), `positions` (poses; output.positions_hz
sets their rate: the page interpolates between rows), `messages` (tx and rx rows: links from sender to
each candidate receiver, delivered or lost), `detections` (FN events with their verdict) and `ghosts`
(accepted objects no vehicle takes, where they were put). Large runs
are sampled to stay under the size budget; each sampling is said in `notes`, which the page shows.
"""

import tomllib
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from desim.errors import ConfigError

MAX_POSE_ROWS = 500_000
"""Poses embedded at most (about 22 bytes of JSON each: 11 MB); more rows keep every k-th instant (our
choice: with MAX_MESSAGES links, at most about 15 MB, under the 20 MB budget)."""
MAX_MESSAGES = 6_000
"""Messages drawn as links at most (receivers of each included); more are sampled evenly by msg_id."""
MAX_LINKS_PER_MESSAGE = 60
"""Receivers drawn per message at most (the nearest first)."""


def net_file(folder: Path) -> Path:
    """The SUMO network of the run: the net-file of the run's copy of its configuration (sumo/input/),
    else of the configuration config.resolved.toml names (run folders of older desim versions)."""
    configs = sorted((folder / "sumo" / "input").glob("*.sumocfg"))
    resolved = folder / "config.resolved.toml"
    if not configs and resolved.is_file():
        configs = [Path(tomllib.loads(resolved.read_text())["scenario"]["sumo_config"])]
    for cfg in configs:
        node = ElementTree.parse(cfg).getroot().find(".//net-file") if cfg.is_file() else None
        if node is not None:
            path = Path(node.get("value").split(",")[0])
            return path if path.is_absolute() else (cfg.parent / path).resolve()
    raise ConfigError(f"view: {folder}: no SUMO network found (sumo/input/*.sumocfg, config.resolved.toml)")


def lanes(folder: Path) -> list[list[float]]:
    """Every lane's centre line as a flat [x0, y0, x1, y1, ...] list, m (0.1 m precision)."""
    import sumolib

    net = sumolib.net.readNet(str(net_file(folder)), withInternal=True)
    return [
        [round(c, 1) for point in lane.getShape() for c in point]
        for edge in net.getEdges(withInternal=True)
        for lane in edge.getLanes()
    ]


def _table(folder: Path, name: str, columns: list[str]) -> pd.DataFrame:
    path = folder / f"{name}.parquet"
    if not path.is_file():
        return pd.DataFrame(columns=columns)
    return pq.read_table(path, columns=columns).to_pandas()


def vehicles(folder: Path) -> pd.DataFrame:
    """Vehicle id, role (av / connected / legacy), bad sensor, length and width, in an index order."""
    return _table(folder, "vehicles", ["vehicle_id", "role", "bad_sensor", "length_m", "width_m", "type_id"])


def frames(folder: Path, index: dict[str, int], notes: list[str]) -> dict[str, list]:
    """Poses by instant: times, and per instant the vehicle indices, x, y (0.1 m), heading (0.01 rad),
    speed (0.1 m/s) as integer lists."""
    pos = _table(folder, "positions", ["t_s", "vehicle_id", "x_m", "y_m", "heading_rad", "speed_mps"])
    if pos.empty:
        notes.append("no positions table (output.positions = false): no vehicles to draw")
        return {"t": [], "f": []}
    times = np.unique(pos.t_s.to_numpy())
    keep_every = int(np.ceil(len(pos) / MAX_POSE_ROWS))
    if keep_every > 1:
        times = times[::keep_every]
        pos = pos[pos.t_s.isin(times)]
        notes.append(f"poses sampled: every {keep_every}th recorded instant ({len(times)} instants)")
    out = []
    for _t, g in pos.groupby("t_s", sort=True):
        out.append(
            [
                g.vehicle_id.map(index).fillna(-1).astype(int).tolist(),
                np.round(g.x_m.to_numpy() * 10).astype(int).tolist(),
                np.round(g.y_m.to_numpy() * 10).astype(int).tolist(),
                np.round(g.heading_rad.to_numpy() * 100).astype(int).tolist(),
                np.round(g.speed_mps.to_numpy() * 10).astype(int).tolist(),
            ]
        )
    return {"t": [round(float(t), 3) for t in times], "f": out}


def messages(folder: Path, index: dict[str, int], notes: list[str]) -> dict[str, list]:
    """Links of sampled messages: class names, and per message [t_start_s, class, sender, [receiver,
    delivered (1/0)] ...] (the nearest MAX_LINKS_PER_MESSAGE receivers)."""
    cols = ["msg_id", "cls", "event", "sender", "receiver", "t_start_s", "outcome", "distance_m", "relay"]
    msgs = _table(folder, "messages", cols)
    rx = msgs[(msgs.event == "rx") & (msgs.relay == "")]
    if rx.empty:
        return {"classes": [], "m": []}
    ids = np.unique(rx.msg_id.to_numpy())
    if len(ids) > MAX_MESSAGES:
        ids = ids[np.linspace(0, len(ids) - 1, MAX_MESSAGES).astype(int)]
        rx = rx[rx.msg_id.isin(ids)]
        notes.append(f"messages sampled: {MAX_MESSAGES} of {len(np.unique(msgs.msg_id))} drawn, evenly by id")
    classes = sorted(rx.cls.unique())
    rx = rx.sort_values(["msg_id", "distance_m"], na_position="last")
    out = []
    for _mid, g in rx.groupby("msg_id", sort=True):
        g = g.head(MAX_LINKS_PER_MESSAGE)
        links = [
            [index.get(r, -1), int(o == "delivered")] for r, o in zip(g.receiver, g.outcome, strict=True)
        ]
        first = g.iloc[0]
        out.append(
            [round(float(first.t_start_s), 4), classes.index(first.cls), index.get(first.sender, -1), links]
        )
    return {"classes": classes, "m": out}


def fn_events(folder: Path, index: dict[str, int]) -> list[list]:
    """FN events: [t_s, AV, target vehicle, verdict, decision, kind] per `detections` row."""
    det = _table(folder, "detections", ["t_s", "av", "target", "verdict", "decision", "kind"])
    return [
        [round(float(r.t_s), 3), index.get(r.av, -1), index.get(r.target, -1), r.verdict, r.decision, r.kind]
        for r in det.itertuples()
    ]


def ghosts(folder: Path, index: dict[str, int]) -> list[list]:
    """Ghosts: [t_s, AV, x_m, y_m, near a vehicle (1/0)] per `ghosts` row (none in older run folders)."""
    g = _table(folder, "ghosts", ["t_s", "av", "x_m", "y_m", "near_vehicle"])
    return [
        [
            round(float(r.t_s), 3),
            index.get(r.av, -1),
            round(float(r.x_m), 2),
            round(float(r.y_m), 2),
            int(r.near_vehicle),
        ]
        for r in g.itertuples()
    ]


def replay_data(folder: Path) -> dict[str, object]:
    """Everything the page draws, as JSON-ready values."""
    import json

    folder = Path(folder)
    if not (folder / "summary.json").is_file():
        raise ConfigError(f"view: {folder} is not a complete run folder (no summary.json)")
    summary = json.loads((folder / "summary.json").read_text())
    notes: list[str] = []
    fleet = vehicles(folder)
    index = {v: i for i, v in enumerate(fleet.vehicle_id)}
    return {
        "run": folder.resolve().name,
        "scenario": summary.get("scenario", ""),
        "summary": {k: v for k, v in summary.items() if isinstance(v, int | float | str) or v is None},
        "lanes": lanes(folder),
        "vehicles": {
            "id": fleet.vehicle_id.tolist(),
            "role": fleet.role.tolist(),
            "bad": fleet.bad_sensor.astype(bool).astype(int).tolist(),
            "len": fleet.length_m.round(2).tolist(),
            "wid": fleet.width_m.round(2).tolist(),
            "type": fleet.type_id.tolist(),
        },
        "poses": frames(folder, index, notes),
        "messages": messages(folder, index, notes),
        "fn": fn_events(folder, index),
        "ghosts": ghosts(folder, index),
        "notes": notes,
    }
