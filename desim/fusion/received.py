"""Received superframe objects at an AV's evaluation: predicted to now, with who sent them and whether
each is the receiver itself (see desim.fusion.loop)."""

from dataclasses import dataclass

import numpy as np

from desim.fusion import received_core
from desim.geometry import box_frames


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
    superframes: list, now_s: float, *, q_m2ps3: float, own_poses: np.ndarray, own_box_now, self_gate_m: float
) -> Received:
    """The objects of received superframes, each predicted from its superframe's time t_s to now_s, and
    whether each is the receiver itself: at either of the object's two instants where the sender knew it
    best, within self_gate_m of the receiver's box then (an AV knows its past poses): its sent position
    at t_s, or that position taken back to its last measurement (t_s - age_s, at the sent velocity: what
    the sender's prediction added). A turning receiver seen with a lagging velocity is off by metres at t_s
    but not at its measurement. `own_poses`: the receiver's pose table (OwnBoxes.table: rows t_s, x, y,
    heading, length, width, times ascending, the last now): its box at an instant from the first row to
    now has the centre interpolated and the heading and size of the first row not earlier; where neither
    instant is known, the predicted position is gated against `own_box_now` (xy (1,2), heading, length,
    width). `superframes`: (sender id, superframe), all evaluated in one compiled pass
    (desim.fusion.received_core)."""
    if not superframes:
        return Received.concatenate([])
    n = np.array([len(sf.xy_m) for _, sf in superframes])
    packed = np.concatenate([sf.packed for _, sf in superframes])
    sent = np.repeat(np.array([(sf.t_s, sf.ref_x_m, sf.ref_y_m) for _, sf in superframes]), n, axis=0)
    t_sent_s = np.ascontiguousarray(sent[:, 0])
    dt_s = now_s - t_sent_s
    if (dt_s < 0).any():
        raise ValueError("a superframe's t_s is after now_s (prediction runs forward in time)")
    heading = np.ascontiguousarray(own_poses[:, 3])  # cosines and sines as numpy's (contiguous) SIMD gives
    centre, c, s, half_length, half_width = box_frames(*own_box_now)
    own_now = np.array([centre[0, 0], centre[0, 1], c[0], s[0], half_length[0], half_width[0]])
    xy_m, cov_m2, itself = received_core.objects(
        packed, t_sent_s, dt_s, dt_s**3, float(q_m2ps3), own_poses, np.cos(heading), np.sin(heading),
        own_now, float(self_gate_m),
    )  # fmt: skip
    senders = np.repeat(np.array([sender for sender, _ in superframes], dtype=object), n)
    return Received(xy_m, packed[:, 2:4], cov_m2, sent[:, 1:], senders, itself)


class OwnBoxes:
    """The AVs' boxes at their own LIDAR frames, kept for the fusion window plus a second, and looked up at
    any instant by linear interpolation of the centre (the heading and size of the later frame)."""

    def __init__(self, window_s: float):
        self.window_s = window_s
        self._poses: dict[str, list[tuple[float, float, float, float, float, float]]] = {}
        """AV -> its (t_s, x, y, heading, length, width) at its frames, oldest first."""
        self._pruned_s = 0.0

    def remember(self, now_s: float, world, rows: np.ndarray) -> None:
        """The boxes of the AVs in `rows` now (extrapolated from the last SUMO step); AVs that left and
        frames older than the window plus a second are forgotten."""
        w = world
        z_m = w.motion().at_rows(now_s, rows)
        horizon_s = now_s - self.window_s - 1.0
        for i, r in enumerate(rows.tolist()):
            poses = self._poses.setdefault(w.ids[r], [])
            poses.append((now_s, z_m[i].real, z_m[i].imag, w.heading_rad[r], w.length_m[r], w.width_m[r]))
            while poses[0][0] < horizon_s:
                poses.pop(0)
        if now_s - self._pruned_s >= self.window_s:
            for vid in [v for v in self._poses if v not in w.index]:
                del self._poses[vid]
            self._pruned_s = now_s

    def table(self, vehicle_id: str, box_now: tuple, now_s: float) -> np.ndarray:
        """The AV's pose table for received_objects: its remembered frames before now_s and its box now
        (`box_now`: xy (1,2), heading, length, width)."""
        (xy_now,), (heading_now,), (length_now,), (width_now,) = box_now
        past = [p for p in self._poses.get(vehicle_id, []) if p[0] < now_s]
        return np.array([*past, (now_s, xy_now[0], xy_now[1], heading_now, length_now, width_now)])
