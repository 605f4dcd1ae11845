"""Conflicts from the time to collision, found by desim at every SUMO step (truth.conflicts = "ttc").

Following: each vehicle's leader as SUMO sees it (same lane or the next lanes of its route, within
LEADER_RANGE_M): TTC = gap / (v_follower - v_leader) while the follower is faster, the gap from the
follower's front to the leader's back [Hayward 1972; the SSM device's lead/follow TTC,
sumo.dlr.de/docs/Simulation/Output/SSM_Device.html]. Crossing and merging: SUMO's junction foes of every
vehicle inside a junction or whose lane ends within JUNCTION_RANGE_M (vehicle.getJunctionFoes): at their
current speeds each of the two is in the conflict area from d_entry / v until (d_exit + length) / v; when
the two intervals overlap they meet when the later one enters, TTC = the later entry time (the SSM
device's crossing TTC at constant speeds; 0 when both are in it).

A conflict is a pair whose TTC fell below truth.ttc_threshold_s. It stays open while the pair is seen
below the threshold again within EXTRA_TIME_S, then becomes two `conflicts` rows (ego and foe swapped,
as the SSM device reports a conflict from both vehicles): the first and last instant below the
threshold, the minimum TTC, when, and where (the point of contact predicted then: the ego's front moved
along its heading by the gap, or by its distance to the conflict area). Only open conflicts are held.

Why not SUMO's SSM device by default (still truth.conflicts = "ssm"): it keeps every encounter's whole
trajectory while two vehicles stay within its 50 m, in dense traffic their whole trip. Bare SUMO on the
dense road at 1,000 vehicles, 100 s: 7 s CPU and 331 MB without it, 73 s and 2.2 GB with it (this VM,
2026-12-17).
"""

import numpy as np

from desim.truth.ssm import CONFLICTS_SCHEMA

LEADER_RANGE_M = 150.0
"""Our choice: a follower closing in at 50 m/s is 3 s from its leader at 150 m."""
JUNCTION_RANGE_M = 100.0
"""Our choice: at 33 m/s (120 km/h) a vehicle is 3 s from a conflict area at 100 m."""
EXTRA_TIME_S = 5.0  # SUMO SSM device default --device.ssm.extratime: 5 s
SWEEP_PERIOD_S = 1.0
"""Our choice: how often conflicts no longer seen are written (rows keep their own instants)."""


def following_ttc_s(gap_m: np.ndarray, follower_mps: np.ndarray, leader_mps: np.ndarray) -> np.ndarray:
    """TTC of followers behind leaders at these gaps (inf where the follower is not faster; 0 overlapping)."""
    closing = follower_mps - leader_mps
    out = np.full(len(gap_m), np.inf)
    np.divide(np.maximum(gap_m, 0.0), closing, out=out, where=closing > 0)
    return out


def _occupancy_s(entry_m, exit_m, length_m, speed_mps) -> tuple[np.ndarray, np.ndarray]:
    """When a vehicle at these distances from a conflict area is in it, at constant speed: (from, until)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t_in = np.where(entry_m <= 0, 0.0, entry_m / speed_mps)
        t_out = (exit_m + length_m) / speed_mps
    t_in = np.where(np.isnan(t_in), np.inf, t_in)
    t_out = np.where(speed_mps > 0, t_out, np.where(exit_m + length_m > 0, np.inf, -np.inf))
    return t_in, t_out


def crossing_ttc_s(ego: tuple, foe: tuple) -> np.ndarray:
    """TTC of pairs approaching a shared conflict area: `ego`, `foe` = (entry_m, exit_m, length_m, speed_mps)
    arrays (distances from each front); inf where their occupancy intervals do not overlap."""
    ego_in, ego_out = _occupancy_s(*ego)
    foe_in, foe_out = _occupancy_s(*foe)
    meet = np.maximum(ego_in, foe_in)
    return np.where((ego_in < foe_out) & (foe_in < ego_out) & np.isfinite(meet), meet, np.inf)


class TtcConflicts:
    """Step hook finding conflicts (see the module docstring); writes the `conflicts` table."""

    def __init__(self, *, world, bridge, table, threshold_s: float):
        """`bridge`: a SumoBridge started with leader_range_m (its steps carry each vehicle's leader)."""
        self.world, self.bridge, self.table, self.threshold_s = world, bridge, table, threshold_s
        self._open: dict[tuple[str, str], list] = {}
        """(ego, foe) in id order -> [first, last instant below the threshold, min TTC, its instant, x, y]."""
        self._pairs: set[tuple[str, str]] = set()
        """Pairs with a written conflict whose two vehicles may still meet again (both on the road)."""
        self._pairs_gone = 0
        """Pairs with a written conflict of which a vehicle has left (vehicle ids are never reused)."""
        self._next_sweep_s = SWEEP_PERIOD_S
        self.min_ttc_s: float | None = None

    @staticmethod
    def column(bridge) -> tuple[str, type, float, object]:
        """The static column it reads (name, dtype, default, hook giving it for a departing vehicle)."""
        return "min_gap_m", np.float64, 0.0, lambda vid: {"min_gap_m": bridge.min_gap_m(vid)}

    def on_step(self, data) -> None:
        t_s, w = data.states.t_s, self.world
        front = data.states.front_xy_m
        heading = w.heading_rad
        for ego, foe, ttc, ahead_m in (self._following(data.states), self._crossing(data.states)):
            hit = np.flatnonzero(ttc < self.threshold_s)
            if len(hit):
                e = ego[hit]
                x = front[e, 0] + ahead_m[hit] * np.cos(heading[e])
                y = front[e, 1] + ahead_m[hit] * np.sin(heading[e])
                self._note(t_s, e, foe[hit], ttc[hit], x, y)
        if t_s >= self._next_sweep_s - 1e-9:
            self._next_sweep_s += SWEEP_PERIOD_S
            self._close(lambda c: c[1] < t_s - EXTRA_TIME_S)
            self._forget_gone_pairs()

    def _following(self, states) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(follower rows, leader rows, TTC, gap) of every vehicle and each vehicle ahead of it on its route
        within LEADER_RANGE_M: the leader, the leader's leader and so on (as the SSM device, which traces
        every vehicle ahead in range: a hard brake two cars ahead is a conflict before the car between
        reacts)."""
        leaders, sumo_gap_m = states.leaders
        w = self.world
        lead = np.fromiter((w.index.get(v, -1) for v in leaders), np.intp, len(leaders))
        gap_to_lead_m = sumo_gap_m + w.column("min_gap_m")  # SUMO's gap starts after the follower's minGap
        ego = np.flatnonzero(lead >= 0)
        foe, gap_m = lead[ego], gap_to_lead_m[ego]
        hops = []
        while len(ego):
            hops.append((ego, foe, gap_m))
            beyond = lead[foe]
            gap_m = gap_m + w.length_m[foe] + gap_to_lead_m[foe]
            go = (beyond >= 0) & (beyond != ego) & (gap_m <= LEADER_RANGE_M)
            ego, foe, gap_m = ego[go], beyond[go], gap_m[go]
        ego, foe, gap_m = (
            (np.concatenate(parts) for parts in zip(*hops, strict=True)) if hops else (ego, foe, gap_m)
        )
        speed = w.speed_mps
        return ego, foe, following_ttc_s(gap_m, speed[ego], speed[foe]), gap_m

    def _crossing(self, states) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(ego rows, foe rows, TTC, ego's distance to the conflict area) of the junction foes."""
        w, lane_length_m = self.world, self.bridge.lane_length_m
        rows = []
        for i, (lane, pos_m) in enumerate(zip(states.lane_id, states.lane_pos_m.tolist(), strict=True)):
            if not lane:  # parked off the road
                continue
            if lane.startswith(":") or lane_length_m(lane) - pos_m < JUNCTION_RANGE_M:
                for foe in self.bridge.junction_foes(w.ids[i], JUNCTION_RANGE_M):
                    j = w.index.get(foe[0], -1)
                    if j >= 0:
                        rows.append((i, j, *foe[1:5]))
        if not rows:
            empty = np.empty(0)
            return empty.astype(np.intp), empty.astype(np.intp), empty, empty
        a = np.array(rows, dtype=float)
        ego, foe = a[:, 0].astype(np.intp), a[:, 1].astype(np.intp)
        length, speed = w.length_m, w.speed_mps
        ttc = crossing_ttc_s(
            (a[:, 2], a[:, 4], length[ego], speed[ego]), (a[:, 3], a[:, 5], length[foe], speed[foe])
        )
        return ego, foe, ttc, np.maximum(a[:, 2], 0.0)

    def _note(self, t_s: float, ego, foe, ttc, x, y) -> None:
        ids = self.world.ids
        for e, f, value, px, py in zip(
            ego.tolist(), foe.tolist(), ttc.tolist(), x.tolist(), y.tolist(), strict=True
        ):
            a, b = ids[e], ids[f]
            key = (a, b) if a < b else (b, a)
            c = self._open.get(key)
            if c is None:
                self._open[key] = [t_s, t_s, value, t_s, px, py]
                continue
            c[1] = t_s
            if value < c[2]:
                c[2:] = value, t_s, px, py

    def _close(self, done) -> None:
        """Write the open conflicts for which done(entry) holds, both ways round."""
        for key in [k for k, c in self._open.items() if done(c)]:
            first, last, ttc, t_min, x, y = self._open.pop(key)
            for ego, foe in (key, key[::-1]):
                row = (ego, foe, first, last, ttc, t_min, x, y)
                self.table.append(**dict(zip(CONFLICTS_SCHEMA, row, strict=True)))
            self._pairs.add(key)
            self.min_ttc_s = ttc if self.min_ttc_s is None else min(self.min_ttc_s, ttc)

    def _forget_gone_pairs(self) -> None:
        """Count, then drop, the written pairs of which a vehicle has left: memory stays bounded by the
        vehicles on the road, not by every conflict of the run."""
        index = self.world.index
        gone = [p for p in self._pairs if (p[0] not in index or p[1] not in index) and p not in self._open]
        self._pairs.difference_update(gone)
        self._pairs_gone += len(gone)

    def finish(self) -> None:
        self._close(lambda c: True)

    def summary(self) -> dict[str, object]:
        return {"min_ttc_s": self.min_ttc_s, "conflicts": self._pairs_gone + len(self._pairs)}
