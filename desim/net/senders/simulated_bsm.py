"""Simulated BSMs (thesis 6.2.2): each AV, at its BSM instant, sends a BSM Part 1 for every confirmed track
of its perception that is neither itself nor near a vehicle whose real BSM it received lately.

Position, speed and heading come from the track estimate; acceleration, size (and heading below
SIMULATED_BSM_MIN_SPEED_MPS) are J2735 "unavailable"; the TemporaryID is that of "<AV>/track<id>".
"""

from typing import Protocol

import numpy as np

from desim import messages
from desim.geometry import box_distance_m
from desim.messages.heard_bsms import HeardBsms
from desim.net.batches import Outgoing
from desim.net.frames import Message
from desim.net.senders.common import SenderKit

SIMULATED_BSM_HEARD_S = 0.3
"""A vehicle whose real BSM an AV received this recently is connected (three 10 Hz BSM periods, as
desim.perception.pipeline.BSM_MAX_AGE_S: design choice)."""
SIMULATED_BSM_GATE_M = 2.5
"""A track this close to the box of such a vehicle (or of the AV) is that vehicle: the tracker's
metre-level error plus the BSM's age (design choice, unverified)."""
SIMULATED_BSM_MAX_TRACK_AGE_S = 0.3
"""Tracks measured within the last three LIDAR frames (10 Hz, thesis 4.1): design choice."""
SIMULATED_BSM_MIN_SPEED_MPS = 0.5
"""Below this the estimated velocity gives no heading: J2735 "unavailable" (design choice, unverified)."""


class Tracks(Protocol):
    """An AV's confirmed tracks (desim.perception.pipeline.Perception)."""

    tracks_t_s: float | None

    def local_map(self, vehicle_id: str): ...


class SimulatedBsmSender:
    """Called by the BsmSender with the AVs that sent a BSM now; hands each simulated BSM to `out`."""

    def __init__(self, kit: SenderKit, *, tracks: Tracks, heard: HeardBsms):
        """`heard`: the real BSMs each AV received (subscribed to delivered BSMs by the run)."""
        self.kit = kit
        self.tracks, self.heard = tracks, heard

    def on_schedule(self, now_s: float, rows: np.ndarray) -> None:
        for row in rows:
            self._send(now_s, int(row))

    def targets(self, now_s: float, row: int):
        """(track ids, xy, velocity) predicted to now of the AV's confirmed tracks that lie farther than
        SIMULATED_BSM_GATE_M from the AV's own box and from the box of every vehicle whose real BSM it
        received within SIMULATED_BSM_HEARD_S (predicted to now at its speed)."""
        w, av = self.kit.world, self.kit.world.ids[row]
        tracks = self.tracks.local_map(av)
        t_tracks_s = self.tracks.tracks_t_s
        dt_s = 0.0 if t_tracks_s is None else max(now_s - t_tracks_s, 0.0)
        xy = tracks.xy_m + tracks.vel_mps * dt_s
        keep = tracks.age_s + dt_s <= SIMULATED_BSM_MAX_TRACK_AGE_S
        boxes = [(now_s, w.x_m[row], w.y_m[row], 0.0, w.heading_rad[row], w.length_m[row], w.width_m[row])]
        boxes += [v for v in self.heard.of(av).values() if now_s - v.t_s <= SIMULATED_BSM_HEARD_S]
        t, x, y, speed, heading, length, width = np.array(boxes, dtype=float).T
        known = np.isfinite(np.column_stack((x, y, speed, heading))).all(axis=1)
        if keep.any() and known.any():
            t, x, y, speed, heading = t[known], x[known], y[known], speed[known], heading[known]
            age_s = now_s - t
            centres = np.column_stack(
                (x + speed * np.cos(heading) * age_s, y + speed * np.sin(heading) * age_s)
            )
            gap_m = box_distance_m(xy, centres, heading, length[known], width[known])
            keep &= gap_m.min(axis=1) > SIMULATED_BSM_GATE_M
        return tracks.track_ids[keep], xy[keep], tracks.vel_mps[keep]

    def _send(self, now_s: float, row: int) -> None:
        track_ids, xy, vel = self.targets(now_s, row)
        if not len(track_ids):
            return
        av = self.kit.world.ids[row]
        names = [f"{av}/track{int(t)}" for t in track_ids]
        speed = np.hypot(vel[:, 0], vel[:, 1])
        heading = np.where(speed >= SIMULATED_BSM_MIN_SPEED_MPS, np.arctan2(vel[:, 1], vel[:, 0]), np.nan)
        unavailable = dict.fromkeys(("accel_mps2", "length_m", "width_m"), np.full(len(names), np.nan))
        counts = np.array([self.kit.numbering.next_count(v) for v in names])
        fields = messages.bsm_fields(
            names, x_m=xy[:, 0], y_m=xy[:, 1], heading_rad=heading, speed_mps=speed, **unavailable,
            t_s=now_s, msg_count=counts, geo=self.kit.codec.geo,
        )  # fmt: skip
        device = self.kit.devices.index[av]
        payloads = messages.encode_bsms(fields)
        for i, name in enumerate(names):
            message = Message(self.kit.numbering.next_id(), "bsm", av, now_s, payloads[i], simulated_for=name)
            self.kit.out.put(Outgoing(message, device, row))
