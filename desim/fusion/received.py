"""Received superframe objects at an AV's evaluation: predicted to now, with who sent them and whether
each is the receiver itself (see desim.fusion.loop)."""

from dataclasses import dataclass

import numpy as np

from desim.fusion.transform import predict_to
from desim.geometry import box_distance_pairs_m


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
    superframes: list, now_s: float, *, q_m2ps3: float, own_box_now, self_gate_m: float
) -> Received:
    """The objects of received superframes, each predicted from its superframe's time t_s to now_s, and
    whether each is the receiver itself: its sent position within self_gate_m of the receiver's box at
    t_s (`own_box_then`: xy (1,2), heading, length, width), or without that box, its predicted position
    within self_gate_m of the box now. `superframes`: (sender id, superframe, own_box_then or None), all
    evaluated in one set of array operations."""
    if not superframes:
        return Received.concatenate([])
    n = np.array([len(sf.xy_m) for _, sf, _ in superframes])
    sent_xy = np.concatenate([sf.xy_m for _, sf, _ in superframes]).reshape(-1, 2)
    vel = np.concatenate([sf.vel_mps for _, sf, _ in superframes]).reshape(-1, 2)
    cov, vel_cov, pos_vel_cov = (
        np.concatenate([getattr(sf, name) for _, sf, _ in superframes]).reshape(-1, 2, 2)
        for name in ("cov_m2", "vel_cov_m2ps2", "pos_vel_cov_m2ps")
    )
    age_s = np.repeat([now_s - sf.t_s for _, sf, _ in superframes], n)
    xy_m, cov_m2 = predict_to(sent_xy, vel, cov, vel_cov, pos_vel_cov, age_s, q_m2ps3)
    then = np.repeat([box is not None for _, _, box in superframes], n)
    boxes = [box if box is not None else own_box_now for _, _, box in superframes]
    centre, heading, length, width = (
        np.repeat(np.concatenate([b[k] for b in boxes]), n, axis=0) for k in range(4)
    )
    points = np.where(then[:, None], sent_xy, xy_m)
    gap_m = box_distance_pairs_m(points, centre, heading, length, width)
    sensors = np.repeat([[sf.ref_x_m, sf.ref_y_m] for _, sf, _ in superframes], n, axis=0)
    senders = np.repeat(np.array([sender for sender, _, _ in superframes], dtype=object), n)
    return Received(xy_m, vel, cov_m2, sensors, senders, gap_m <= self_gate_m)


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
