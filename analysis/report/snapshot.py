"""A top view of one FN event: the AV, the vehicle it missed, and the AVs whose superframes reached it.

With a `positions` table (t_s, vehicle_id, x_m, y_m, heading_rad; output.positions) in the run folder
the figure is a true top view of every vehicle at the event time; without one it is a range view: the
distances the detection (AV -> target) and the messages (sender -> AV) recorded, at arbitrary bearings.
The LIDAR range and the fusion window are the run's own (config.resolved.toml: perception.max_range_m,
fusion.window_s; desim.config's defaults where the file or the key is absent).
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.plotting import new_figure, save_figure
from analysis.report.aggregate import size_column
from analysis.report.readers import DEFAULT_SIZE_M, read_positions, read_receptions, read_sizes
from analysis.run_files import config_value, read_run_config

RANGE_KEY, WINDOW_KEY = "perception.max_range_m", "fusion.window_s"


@dataclass
class Snapshot:
    """One FN event and what the run recorded around it."""

    event: dict
    senders: pd.DataFrame
    """Superframe senders heard by the AV in the fusion window: sender, distance_m, outcome (latest)."""
    positions: pd.DataFrame | None
    """Vehicles at the event time (vehicle_id, x_m, y_m, heading_rad, length_m, width_m), if recorded."""
    range_m: float
    """The run's LIDAR range (perception.max_range_m)."""

    @property
    def shared_range_m(self) -> float:
        """A sender farther than this shares no object with the AV (both must be within range_m of it)."""
        return 2 * self.range_m


def pick_event(detections: pd.DataFrame) -> dict | None:
    """The FN event to show: a passed one with the largest interaction, else the largest failed one."""
    if detections is None or detections.empty:
        return None
    d = detections.assign(_passed=detections["verdict"] == "passed")
    d = d.sort_values(["_passed", size_column(d), "t_s"], ascending=[False, False, True])
    return d.drop(columns="_passed").iloc[0].to_dict()


def superframe_senders(rx: pd.DataFrame, av: str, t_s: float, window_s: float) -> pd.DataFrame:
    """Latest superframe reception of each sender at `av` starting in [t_s - window_s, t_s]."""
    m = rx[(rx["cls"] == "superframe") & (rx["receiver"] == av)]
    m = m[(m["t_start_s"] >= t_s - window_s) & (m["t_start_s"] <= t_s)]
    m = m.sort_values("t_start_s").groupby("sender", as_index=False).last()
    return m[["sender", "distance_m", "outcome", "path"]].sort_values("distance_m", ignore_index=True)


def load_snapshot(detections: pd.DataFrame) -> tuple[Snapshot, Path] | None:
    """The event pick_event chooses among `detections` (rows of several runs, with a `folder` column)."""
    event = pick_event(detections)
    if event is None:
        return None
    folder = Path(event["folder"])
    config, config_path = read_run_config(folder)
    window_s = config_value(config, WINDOW_KEY, config_path)
    range_m = config_value(config, RANGE_KEY, config_path)
    rx = read_receptions(folder)
    empty = pd.DataFrame(columns=["sender", "distance_m", "outcome", "path"])
    senders = empty if rx is None else superframe_senders(rx, event["av"], event["t_s"], window_s)
    return Snapshot(event, senders, _positions_at(folder, event["t_s"]), range_m), folder


def draw(snapshot: Snapshot, title: str, path: Path) -> Path:
    if snapshot.positions is not None and not snapshot.positions.empty:
        return _draw_top_view(snapshot, title, path)
    return _draw_range_view(snapshot, title, path)


def _draw_range_view(s: Snapshot, title: str, path: Path) -> Path:
    fig = new_figure(6.4, 6.4)
    ax = fig.add_subplot()
    e = s.event
    ax.add_patch(
        _circle((0, 0), s.range_m, ls="--", fill=False, color="grey", label=f"LIDAR range {s.range_m:g} m")
    )
    ax.plot([0], [0], "s", color="tab:blue", ms=10, label=f"AV {e['av']}")
    near = s.senders[s.senders["distance_m"].astype(float) <= s.shared_range_m]
    n = len(near) + 1
    angles = np.pi / 2 + 2 * np.pi * np.arange(n) / n
    colour = "tab:green" if e["verdict"] == "passed" else "tab:red"
    tx, ty = e["distance_m"] * np.cos(angles[0]), e["distance_m"] * np.sin(angles[0])
    ax.plot(
        [tx],
        [ty],
        "X",
        color=colour,
        ms=12,
        label=f"FN {e['target']} ({e['kind']}, {'occluded' if e['occluded'] else 'visible'}): {e['verdict']}",
    )
    ax.plot([0, tx], [0, ty], color=colour, lw=1)
    for angle, row in zip(angles[1:], near.itertuples(), strict=True):
        ok = row.outcome == "delivered"
        x, y = row.distance_m * math.cos(angle), row.distance_m * math.sin(angle)
        ax.plot([x], [y], "^", color="tab:cyan" if ok else "lightgrey", ms=9)
        ax.annotate(
            "",
            (0, 0),
            (x, y),
            arrowprops={"arrowstyle": "->", "color": "tab:cyan" if ok else "grey", "ls": "-" if ok else ":"},
        )
        ax.text(x, y, f" {row.sender}: {row.outcome}", fontsize=7)
    ax.plot([], [], "^", color="tab:cyan", label="superframe delivered (sender AV)")
    ax.plot([], [], "^", color="lightgrey", label="superframe lost")
    far = len(s.senders) - len(near)
    if far:
        ax.plot([], [], " ", label=f"{far} more sender(s) beyond {s.shared_range_m:g} m (no common objects)")
    lim = max(s.range_m, float(np.nanmax([e["distance_m"], *near["distance_m"].astype(float)]))) * 1.15
    labels = ("m (bearing not recorded)", "m")
    return _finish(fig, ax, centre_xy=(0.0, 0.0), lim=lim, labels=labels, title=title, path=path)


def _draw_top_view(s: Snapshot, title: str, path: Path) -> Path:
    from matplotlib.patches import Polygon

    fig = new_figure(6.4, 6.4)
    ax = fig.add_subplot()
    e, p = s.event, s.positions.set_index("vehicle_id")
    cx, cy = p.loc[e["av"], ["x_m", "y_m"]] if e["av"] in p.index else (0.0, 0.0)
    delivered = set(s.senders.loc[s.senders["outcome"] == "delivered", "sender"])
    for vid, row in p.iterrows():
        colour = (
            "tab:blue"
            if vid == e["av"]
            else "tab:red"
            if vid == e["target"]
            else "tab:cyan"
            if vid in delivered
            else "lightgrey"
        )
        ax.add_patch(Polygon(_box(row), closed=True, color=colour))
        if colour != "lightgrey":
            ax.text(row.x_m, row.y_m, f" {vid}", fontsize=7)
    ax.add_patch(_circle((cx, cy), s.range_m, ls="--", fill=False, color="grey"))
    for label, colour in (
        ("AV", "tab:blue"),
        (f"FN {e['target']}: {e['verdict']}", "tab:red"),
        ("superframe delivered", "tab:cyan"),
        ("other vehicles", "lightgrey"),
    ):
        ax.plot([], [], "s", color=colour, label=label)
    lim = s.range_m * 1.15
    return _finish(fig, ax, centre_xy=(cx, cy), lim=lim, labels=("x (m)", "y (m)"), title=title, path=path)


def _finish(fig, ax, *, centre_xy, lim: float, labels: tuple[str, str], title: str, path: Path) -> Path:
    """Square axes of half-width lim around centre_xy, labels, legend; the figure saved to path."""
    cx, cy = centre_xy
    ax.set(
        xlim=(cx - lim, cx + lim),
        ylim=(cy - lim, cy + lim),
        aspect="equal",
        xlabel=labels[0],
        ylabel=labels[1],
        title=title,
    )
    ax.legend(fontsize=7, loc="lower left")
    return save_figure(fig, path)


def _box(row) -> np.ndarray:
    c, s = math.cos(row.heading_rad), math.sin(row.heading_rad)
    half = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * [row.length_m / 2, row.width_m / 2]
    return np.column_stack(
        (row.x_m + half[:, 0] * c - half[:, 1] * s, row.y_m + half[:, 0] * s + half[:, 1] * c)
    )


def _circle(xy, radius, **kw):
    from matplotlib.patches import Circle

    return Circle(xy, radius, **kw)


def _positions_at(folder: Path, t_s: float) -> pd.DataFrame | None:
    """Vehicles at the recorded instant nearest t_s, with their sizes (None without a positions table)."""
    positions = read_positions(folder)
    if positions is None or positions.empty:
        return None
    nearest = positions["t_s"].iloc[int(np.argmin(np.abs(positions["t_s"].to_numpy(float) - t_s)))]
    at = positions[positions["t_s"] == nearest]
    sizes = read_sizes(folder)
    if sizes is None:
        return at.assign(**DEFAULT_SIZE_M)
    return at.merge(sizes, on="vehicle_id", how="left").fillna(DEFAULT_SIZE_M)
