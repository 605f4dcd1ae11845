"""Received superframe objects at an AV's evaluation: predicted to now, with who sent them and whether
each is the receiver itself (see desim.fusion.loop)."""

from dataclasses import dataclass

import numpy as np

from desim.fusion.transform import predict_to
from desim.geometry import box_distance_m


@dataclass(frozen=True, slots=True)
class Received:
    """m received objects as arrays."""

    xy_m: np.ndarray  # (m, 2) predicted to the evaluation time
    vel_mps: np.ndarray  # (m, 2)
    cov_m2: np.ndarray  # (m, 2, 2) predicted
    sensor_xy_m: np.ndarray  # (m, 2) the sender's position at its superframe time
    sender: np.ndarray  # (m,) object: sender vehicle id
    itself: np.ndarray  # (m,) bool: the receiver itself (self gate)

    @staticmethod
    def concatenate(parts: list["Received"]) -> "Received":
        empty = Received(
            np.zeros((0, 2)),
            np.zeros((0, 2)),
            np.zeros((0, 2, 2)),
            np.zeros((0, 2)),
            np.array([], object),
            np.zeros(0, bool),
        )
        return Received(
            *(np.concatenate([getattr(p, f) for p in (empty, *parts)]) for f in Received.__slots__)
        )

    def select(self, keep: np.ndarray) -> "Received":
        return Received(*(getattr(self, f)[keep] for f in Received.__slots__))


def received_objects(
    sf, now_s: float, *, q_m2ps3: float, own_box_then, own_box_now, self_gate_m: float, sender=""
):
    """A received superframe's objects predicted from its time t_s to now_s, and whether each is the
    receiver itself: its sent position within self_gate_m of the receiver's box at t_s (`own_box_then`:
    xy (1,2), heading, length, width), or without that box, its predicted position within self_gate_m
    of the box now."""
    xy_m, cov_m2 = predict_to(sf.xy_m, sf.vel_mps, sf.cov_m2, now_s - sf.t_s, q_m2ps3)
    gap_m = box_distance_m(*((sf.xy_m, *own_box_then) if own_box_then else (xy_m, *own_box_now)))
    n = len(xy_m)
    sensors = np.repeat([[sf.ref_x_m, sf.ref_y_m]], n, axis=0)
    return Received(
        xy_m, sf.vel_mps, cov_m2, sensors, np.array([sender] * n, dtype=object), gap_m[:, 0] <= self_gate_m
    )


class OwnBoxes:
    """The AVs' boxes at each superframe instant, kept for the fusion window (plus a second)."""

    def __init__(self, window_s: float):
        self.window_s = window_s
        self._boxes: dict[int, tuple[dict[str, int], tuple]] = {}
        """Superframe instant (ms) -> (AV -> index, (xy, heading, length, width) of the AVs' boxes then)."""

    def remember(self, now_s: float, world, rows: np.ndarray) -> None:
        """The boxes of the AVs in `rows` now (extrapolated from the last SUMO step)."""
        w = world
        z_m = w.motion().at_rows(now_s, rows)
        box = (
            np.column_stack((z_m.real, z_m.imag)),
            w.heading_rad[rows],
            w.length_m[rows],
            w.width_m[rows],
        )
        self._boxes[round(now_s * 1000)] = ({w.ids[r]: i for i, r in enumerate(rows)}, box)
        horizon_ms = round((now_s - self.window_s - 1.0) * 1000)
        for t_ms in [t for t in self._boxes if t < horizon_ms]:
            del self._boxes[t_ms]

    def at(self, vehicle_id: str, t_s: float) -> tuple | None:
        """(xy (1,2), heading, length, width) of an AV's box at a superframe instant, if remembered."""
        index, box = self._boxes.get(round(t_s * 1000), ({}, None))
        i = index.get(vehicle_id)
        return None if i is None else tuple(a[i : i + 1] for a in box)
