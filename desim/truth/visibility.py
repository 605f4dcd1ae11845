"""Which vehicles each AV's LIDAR really hit (ground truth from the ray caster's box labels).

Grading needs it twice: the vehicles the AV's last frame hit (the `occluded` flag of an FN event) and
those the frame of each superframe instant hit (`seen_by_avs`: which contributors really saw a vehicle).
Perception hands each frame over (`put(LidarFrame)`); the superframe schedule takes the snapshots.
"""

import numpy as np

from desim.messages.units import SEC_MARK_S
from desim.perception.records import LidarFrame


class Visibility:
    """put(LidarFrame) keeps the last frame; on_superframe_instant keeps what the AVs saw at that instant,
    for `keep_s` (a superframe is graded as long as fusion may use it: window + evaluation delay)."""

    def __init__(self, world, *, keep_s: float):
        self.world, self.keep_s = world, keep_s
        self._frame = LidarFrame([], np.zeros((0, 0)), np.zeros((0, 0), int), [])
        self._index: dict[str, int] = {}
        self._at_superframe: dict[str, list[tuple[float, set[str]]]] = {}

    def put(self, frame: LidarFrame) -> None:
        self._frame, self._index = frame, {v: i for i, v in enumerate(frame.sensors)}

    def visible(self, vehicle_id: str) -> set[str]:
        """Vehicles the AV's last LIDAR frame hit after noise."""
        i, f = self._index.get(vehicle_id), self._frame
        if i is None:
            return set()
        return {f.row_ids[b] for b in np.unique(f.hit_rows[i][np.isfinite(f.ranges_m[i])]) if b >= 0}

    def on_superframe_instant(self, now_s: float, rows: np.ndarray) -> None:
        """Schedule handler: what each AV due now saw in its frame of this instant."""
        for row in rows:
            vid = self.world.ids[row]
            kept = [
                (t_s, seen) for t_s, seen in self._at_superframe.get(vid, []) if now_s - t_s <= self.keep_s
            ]
            self._at_superframe[vid] = [*kept, (now_s, self.visible(vid))]
        if len(self._at_superframe) > 2 * len(self.world.index):  # AVs that left: fusion ignores them
            index = self.world.index
            self._at_superframe = {v: kept for v, kept in self._at_superframe.items() if v in index}

    def seen_by(self, vehicle_id: str, t_s: float) -> set[str]:
        """Vehicles the AV's LIDAR hit in the frame of its superframe of t_s (empty if not that one); t_s as
        received, to the secMark's millisecond."""
        for t_seen, seen in self._at_superframe.get(vehicle_id, ()):
            if abs(t_seen - t_s) <= SEC_MARK_S / 2:
                return seen
        return set()
