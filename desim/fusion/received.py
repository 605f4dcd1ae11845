"""Received superframe objects at an AV's evaluation: predicted to now, with who sent them and whether
each is the receiver itself (see desim.fusion.loop)."""

from dataclasses import dataclass

import numpy as np

from desim.fusion.transform import predict_to
from desim.geometry import box_distance_m, box_distance_pairs_m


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
    superframes: list, now_s: float, *, q_m2ps3: float, own_boxes_at, own_box_now, self_gate_m: float
) -> Received:
    """The objects of received superframes, each predicted from its superframe's time t_s to now_s, and
    whether each is the receiver itself: at either of the object's two instants where the sender knew it
    best, within self_gate_m of the receiver's box then (an AV knows its past poses): its sent position
    at t_s, or that position taken back to its last measurement (t_s - age_s, at the sent velocity: what
    the sender's prediction added). A turning receiver seen with a lagging velocity is off by metres at t_s
    but not at its measurement. `own_boxes_at(t_s (k,))` gives the receiver's boxes then (xy (k, 2),
    heading, length, width, known (k,) bool); where neither is known, the predicted position is gated
    against `own_box_now` (xy (1,2), heading, length, width). `superframes`: (sender id, superframe), all
    evaluated in one set of array operations."""
    if not superframes:
        return Received.concatenate([])
    n = np.array([len(sf.xy_m) for _, sf in superframes])
    sent_xy = np.concatenate([sf.xy_m for _, sf in superframes]).reshape(-1, 2)
    vel = np.concatenate([sf.vel_mps for _, sf in superframes]).reshape(-1, 2)
    cov, vel_cov, pos_vel_cov = (
        np.concatenate([getattr(sf, name) for _, sf in superframes]).reshape(-1, 2, 2)
        for name in ("cov_m2", "vel_cov_m2ps2", "pos_vel_cov_m2ps")
    )
    t_sent_s = np.repeat([sf.t_s for _, sf in superframes], n)
    measured_age_s = np.concatenate([sf.age_s for _, sf in superframes])
    xy_m, cov_m2 = predict_to(sent_xy, vel, cov, vel_cov, pos_vel_cov, now_s - t_sent_s, q_m2ps3)
    m = len(sent_xy)
    instants_s = np.concatenate((t_sent_s, t_sent_s - measured_age_s))
    points = np.concatenate((sent_xy, sent_xy - vel * measured_age_s[:, None]))
    centre, heading, length, width, known = own_boxes_at(instants_s)
    near = known & (box_distance_pairs_m(points, centre, heading, length, width) <= self_gate_m)
    neither = ~known[:m] & ~known[m:]
    near_now = box_distance_m(xy_m, *own_box_now)[:, 0] <= self_gate_m
    itself = near[:m] | near[m:] | (neither & near_now)
    sensors = np.repeat([[sf.ref_x_m, sf.ref_y_m] for _, sf in superframes], n, axis=0)
    senders = np.repeat(np.array([sender for sender, _ in superframes], dtype=object), n)
    return Received(xy_m, vel, cov_m2, sensors, senders, itself)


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

    def at(self, vehicle_id: str, box_now: tuple, now_s: float):
        """own_boxes_at(t_s) of received_objects for an AV whose box now is `box_now` (xy (1,2), heading,
        length, width): between its remembered frames and now, interpolated; unknown before the first."""
        (xy_now,), (heading_now,), (length_now,), (width_now,) = box_now
        past = [p for p in self._poses.get(vehicle_id, []) if p[0] < now_s]
        return poses_at(
            np.array([*past, (now_s, xy_now[0], xy_now[1], heading_now, length_now, width_now)]), now_s
        )


def poses_at(table: np.ndarray, now_s: float):
    """own_boxes_at(t_s) of received_objects over a pose table (rows t_s, x, y, heading, length, width,
    times ascending, the last now_s): the centre interpolated, heading and size of the later row; unknown
    before the first row or after now_s."""

    def boxes(t_s: np.ndarray):
        t = table[:, 0]
        later = np.minimum(np.searchsorted(t, t_s), len(t) - 1)
        xy = np.column_stack((np.interp(t_s, t, table[:, 1]), np.interp(t_s, t, table[:, 2])))
        known = (t_s >= t[0]) & (t_s <= now_s)
        return xy, table[later, 3], table[later, 4], table[later, 5], known

    return boxes
