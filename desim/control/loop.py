"""AVs drive on their own perceived world (issue 4), every AV at once at each LIDAR frame.

At each frame of the `sensing` schedule (10 Hz, right after Perception updated the tracks; with the
default 0.1 s step that is every SUMO step), for every AV under control:
- what it perceives: its confirmed local tracks plus the objects it took from the fused map at its last
  evaluation (its detected FNs, CooperativeFusion.corrections), predicted to now, batched;
- longitudinal: IDM (Treiber et al. 2000) with the vehicle type's SUMO parameters (accel, decel, tau,
  minGap, maxSpeed x speedFactor, capped by the lane's speed limit) on the nearest perceived object ahead
  in its lane corridor (|lateral offset| < half a lane width in its own frame), on the end of a lane its
  route cannot continue from, and on the stop line of a stop-controlled junction; clipped to
  [-emergencyDecel, accel]; commanded with setSpeed (SUMO's checks off: bridge.AV_SPEED_MODE);
- lateral: a change the route needs (SUMO's best lanes: within STRATEGIC_LOOKAHEAD_M per lane of where
  the lane stops serving the route), else a discretionary one when MOBIL's incentive on the perceived
  lanes (politeness 0, keep-right bias) asks for it, is made only if the perceived target lane passes
  MOBIL's safety criterion (Kesting et al. 2007); otherwise the AV waits, and stops at the end of a lane
  it must leave. SUMO makes no change of its own (bridge.AV_LANE_CHANGE_MODE);
- at an all-way stop / stop sign: stop at the line, then go only when no perceived object is in the
  junction area or reaches it within control.yield_window_s; AVs drawn as stop runners do not stop.
Objects from fusion act like local ones; a reaction they cause (braking harder than the local map alone
would, a lane change the local map alone would make, a yield to fused objects only) is an FN reaction.
Reactions go to the `control` table when an AV's state changes. SUMO drives an AV for
control.takeover_delay_s after departure (its tracks need 3 frames); connected and legacy vehicles, and
every AV when perception is off, stay under SUMO. With fusion off the AV drives on its local map.
"""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from desim.config import ControlSection
from desim.control.geometry import approaching_conflict, nearest_per_owner, to_vehicle_frame
from desim.control.models import IdmParams, gap_accepted, idm_accel
from desim.fusion.records import Correction
from desim.perception.pipeline import Perception
from desim.recorder import Table
from desim.roles import Role
from desim.sumo.bridge import SumoBridge
from desim.sumo.stepper import Departure
from desim.world import World

CONTROL_SCHEMA = {
    "t_s": pa.float64(),
    "av": pa.string(),
    "action": pa.string(),
    "lane": pa.string(),
    "target_lane": pa.int32(),
    "speed_mps": pa.float64(),
    "accel_mps2": pa.float64(),
    "gap_m": pa.float64(),
    "gap_rear_m": pa.float64(),
    "other_speed_mps": pa.float64(),
    "from_fusion": pa.bool_(),
}
ACTIONS = ("follow", "lane_change", "lane_change_wait", "lane_change_abort", "slow_fn", "yield")
PARAMS = (
    "accel_mps2",
    "decel_mps2",
    "tau_s",
    "min_gap_m",
    "max_speed_mps",
    "speed_factor",
    "emergency_decel_mps2",
)
STOPPED_MPS = 0.5  # standing at the stop line below this speed (assumption)
STOP_ZONE_M = 4.0  # ... within this distance of the line (assumption)
STOP_BEFORE_M = 1.0  # the front bumper halts about this far before the line (assumption)
SIDES = np.array([[1], [-1]])  # lane index step of side 0 (left) and side 1 (right)
SLOTS = 5  # neighbour slots per AV: 0 lead, 1 left front, 2 left rear, 3 right front, 4 right rear
SLOT_OF = np.array([-1, -1, 3, 4, 0, -1, 1, 2, -1, -1])
"""(lanes to the left + 2) * 2 + behind -> slot (-1: a follower or 2+ lanes away); index it clipped."""
REACTION_MPS2 = 0.1  # a command differs when it changes by more than this
STRATEGIC_LOOKAHEAD_M = 300.0
"""A lane change the route needs is sought this far (per lane to cross) before the lane stops serving it;
no discretionary change into a lane that stops serving it within that distance (assumption)."""


@dataclass
class _Av:
    """Control state of one AV."""

    params: tuple
    depart_s: float
    runner: bool
    active: bool = False
    lane: str = ""
    best: dict = None  # lane index of its edge -> (offset, drivable_m), SUMO's best lanes
    stop_phase: str = ""  # "", "approach" (stop ahead), "hold" (stopped, waiting), "released"
    longitudinal: str = "free"
    lateral: str = ""
    lc_until_s: float = -np.inf


@dataclass
class _Frame:
    """One control step: the controlled AVs (index i) and what they perceive (objects, owner -> i)."""

    now_s: float
    rows: np.ndarray
    ids: tuple
    states: tuple
    lane_ids: tuple
    lanes: list
    owner: np.ndarray
    xy: np.ndarray
    vel: np.ndarray
    fused: np.ndarray
    width: np.ndarray = None
    v0: np.ndarray = None
    v: np.ndarray = None
    lane_pos: np.ndarray = None
    idm: tuple = ()
    dx: np.ndarray = None
    dy: np.ndarray = None
    v_along: np.ndarray = None
    in_lane: np.ndarray = None
    near: np.ndarray = None
    gap_ext: np.ndarray = None
    v_ext: np.ndarray = None
    accel: np.ndarray = None
    static: dict = None
    holding: np.ndarray = None
    a_lead: np.ndarray = None
    a_free: np.ndarray = None


class AutonomousControl:
    """Component of a run (after Perception and CooperativeFusion); see the module docstring."""

    def __init__(
        self,
        cfg: ControlSection,
        *,
        world: World,
        bridge: SumoBridge,
        table: Table,
        period_s: float,
        perception: Perception,
        corrections: Mapping[str, Correction] | None,
        fusion_window_s: float,
    ):
        self.cfg, self.world, self.bridge, self.table = cfg, world, bridge, table
        self.period_s = period_s
        self.perception, self.corrections, self.fusion_window_s = perception, corrections, fusion_window_s
        self.avs: dict[str, _Av] = {}
        self.lanes: dict[str, dict] = {}
        self.counts = dict.fromkeys(ACTIONS, 0)
        self.fn_reactions = 0
        self.taken_over = 0
        self._static_key, self._static = None, {}

    def on_departure(self, departure: Departure) -> None:
        """Start the control state of a departing AV (SUMO drives it until the takeover delay)."""
        if departure.role == Role.AV:
            p = self.bridge.driver_params(departure.vehicle_id)
            params = tuple(p[k] for k in PARAMS)
            self.avs[departure.vehicle_id] = _Av(params, departure.t_s, departure.stop_runner)

    def on_arrival(self, vehicle_id: str, t_s: float) -> None:
        """Forget an AV that left the network."""
        self.avs.pop(vehicle_id, None)

    def _lane(self, lane_id: str) -> dict:
        info = self.lanes.get(lane_id)
        if info is None:
            info = self.lanes[lane_id] = self.bridge.lane_info(lane_id)
        return info

    def _enter_lane(self, vid: str, st: _Av, lane_id: str) -> None:
        st.lane = lane_id
        st.best = {} if lane_id.startswith(":") else self.bridge.best_lanes(vid)
        st.stop_phase = "approach" if self._lane(lane_id)["stop"] and not st.runner else ""

    def _perceived(self, ids: Sequence[str], now_s: float):
        """(owner index into ids, xy_m, vel_mps, from_fusion) of what every AV perceives now."""
        tracks, owner_of = self.perception.tracks, self.perception.owner
        # Perception's AV index -> index into ids; the extra last entry (no track's) takes AVs without one
        to_k = np.full(len(owner_of) + 1, -1)
        to_k[[owner_of.get(v, -1) for v in ids]] = np.arange(len(ids))
        k_of = to_k[tracks.owner]
        conf = (tracks.is_confirmed & (k_of >= 0)).nonzero()[0]
        x = tracks.x[conf]
        dt_s = now_s - tracks.t_s if tracks.t_s is not None else 0.0
        parts = [(k_of[conf], x[:, :2] + x[:, 2:] * dt_s, x[:, 2:])]
        n_local = len(conf)
        if self.corrections is not None:
            for i, vid in enumerate(ids):
                c = self.corrections.get(vid)
                if c is not None and len(c.xy_m) and now_s - c.t_s <= self.fusion_window_s:
                    parts.append((np.full(len(c.xy_m), i), c.xy_m + c.vel_mps * (now_s - c.t_s), c.vel_mps))
        owner, xy, vel = (
            parts[0] if len(parts) == 1 else (np.concatenate(p) for p in zip(*parts, strict=True))
        )
        return owner, xy, vel, np.arange(len(owner)) >= n_local

    def on_frame(self, now_s: float, rows: np.ndarray) -> None:
        """One control step of every AV in `rows` (see the module docstring)."""
        w, avs, takeover_s = self.world, self.avs, self.cfg.takeover_delay_s - 1e-9
        chosen = []
        for r in rows.tolist():
            vid = w.ids[r]
            st = avs.get(vid)
            if st is None:
                continue
            if not st.active and now_s - st.depart_s >= takeover_s:
                self.bridge.take_over(vid)
                st.active = True
                self.taken_over += 1
            if st.active:
                lane = w.lane_id[r]
                if st.lane != lane:
                    self._enter_lane(vid, st, lane)
                chosen.append((r, vid, st, lane))
        if chosen:
            rows, ids, states, lane_ids = zip(*chosen, strict=True)
            self._control(now_s, np.array(rows, dtype=int), ids, states, lane_ids)

    def _statics(self, rows, ids, states, lane_ids) -> dict:
        """Arrays that change only when the set of AVs or one of their lanes changes (cached)."""
        key = (ids, lane_ids)
        if self._static_key == key:
            return self._static
        cfg, k = self.cfg, len(ids)
        lanes = [self._lane(lane) for lane in lane_ids]
        p = np.array([st.params for st in states], dtype=float).reshape(k, len(PARAMS))
        a, b, t_h, s0 = (
            p[:, i] if override is None else np.full(k, override)
            for i, override in enumerate((cfg.accel_mps2, cfg.decel_mps2, cfg.time_headway_s, cfg.min_gap_m))
        )
        index = [int(lane.rsplit("_", 1)[1]) if not lane.startswith(":") else 0 for lane in lane_ids]
        best = [
            [(st.best or {}).get(i + d, (0, np.inf)) for d in (-1, 0, 1)]
            for st, i in zip(states, index, strict=True)
        ]
        # SUMO's best lanes for the lanes right of, at and left of the AV's: offset, drivable metres
        offset = np.array([[o for o, _ in row] for row in best], dtype=int).reshape(k, 3)
        drivable = np.array([[m for _, m in row] for row in best], dtype=float).reshape(k, 3)
        v0 = np.minimum(p[:, 4], p[:, 5] * np.array([ln["max_speed_mps"] for ln in lanes]))
        self._static_key, self._static = (
            key,
            {
                "lanes": lanes,
                "idm": IdmParams(v0, a, b, t_h, s0),
                "min_accel": -p[:, 6],
                "half_length": 0.5 * self.world.length_m[rows],
                "width": np.array([ln["width_m"] for ln in lanes]),
                "n_lanes": np.array([ln["lanes"] for ln in lanes]),
                "lane_length": np.array([ln["length_m"] for ln in lanes]),
                "external": np.array([not lane.startswith(":") for lane in lane_ids], dtype=bool),
                "no_change": offset == 0,
                "sign": np.sign(offset[:, 1]),  # the change the AV's lane needs: +1 left, -1 right
                "lookahead": STRATEGIC_LOOKAHEAD_M * np.abs(offset),
                "drivable": drivable,
                "lane_end": np.where(offset[:, 1] != 0, drivable[:, 1], np.inf),  # where it must leave
                "free_road": np.full(k, np.inf),
                "junction_xy": np.array([ln["junction_xy_m"] for ln in lanes], dtype=float).reshape(k, 2),
                "junction_radius": np.array([ln["junction_radius_m"] for ln in lanes]),
            },
        )
        return self._static

    def _control(self, now_s, rows, ids, states, lane_ids) -> None:
        w, cfg, k = self.world, self.cfg, len(rows)
        st_ = self._statics(rows, ids, states, lane_ids)
        a, s0 = st_["idm"].a_mps2, st_["idm"].s0_m
        owner, xy, vel, fused = self._perceived(ids, now_s)
        f = _Frame(now_s, rows, ids, states, lane_ids, st_["lanes"], owner, xy, vel, fused)
        f.static, f.width, f.v0, f.idm = st_, st_["width"], st_["idm"].v0_mps, st_["idm"]
        f.v, f.lane_pos = w.speed_mps[rows], w.lane_pos_m[rows]
        own_xy = np.array((w.x_m[rows], w.y_m[rows])).T
        f.dx, f.dy, f.v_along = to_vehicle_frame(owner, xy, vel, own_xy, w.heading_rad[rows])
        gap = np.abs(f.dx) - st_["half_length"][owner] - cfg.object_margin_m
        lat = np.rint(f.dy / f.width[owner]).astype(int)  # lanes to the left of the AV's: 0 = its own
        f.in_lane = lat == 0
        slot = SLOT_OF.take((lat + 2) * 2 + (f.dx <= 0), mode="clip")
        key = k * slot + owner
        in_slot = slot >= 0
        masks = np.array((in_slot, in_slot & ~fused))  # all objects, local ones only
        f.near = nearest_per_owner(key, gap, masks, SLOTS * k).reshape(2, SLOTS, k)  # nearest per slot
        f.gap_ext, f.v_ext = np.concatenate((gap, (np.inf,))), np.concatenate((f.v_along, (0.0,)))  # -1: none
        leaders = f.near[:, 0]  # the perceived leader, the local-only one
        lead, leader_gaps, leader_vs = leaders[0], f.gap_ext[leaders], f.v_ext[leaders]
        lead_gap, lead_v = leader_gaps[0], leader_vs[0]
        yielding, yield_fn, dist_line, f.holding = self._stops(f)
        zeros = np.zeros(k)
        # one IDM call: the perceived leader, the local-only leader, free road, lane end, stop line
        a_lead, a_local, a_free, a_end, a_stop = idm_accel(
            f.v,
            np.array((*leader_vs, f.v, zeros, zeros)),
            np.array(
                (
                    *leader_gaps,
                    st_["free_road"],
                    st_["lane_end"] - f.lane_pos,
                    np.where(f.holding, dist_line + s0 - STOP_BEFORE_M, np.inf),
                )
            ),
            f.idm,
            delta=cfg.idm_delta,
        )
        f.a_lead, f.a_free = a_lead, a_free
        # clipped to [-emergencyDecel, accel]: with bounds never 0, min / max give np.clip's bits, cheaper
        f.accel = np.minimum(np.maximum(np.minimum(np.minimum(a_lead, a_end), a_stop), st_["min_accel"]), a)
        self.bridge.set_speeds(ids, np.maximum(f.v + f.accel * self.period_s, 0.0))

        lead_fused = np.concatenate((fused, (False,)))[lead]
        slow_fn = lead_fused & (a_lead < a_local - REACTION_MPS2) & (a_lead <= f.accel + 1e-9)
        follow = (lead >= 0) & (a_lead < a_free - REACTION_MPS2)
        flags = zip(states, yielding.tolist(), slow_fn.tolist(), follow.tolist(), strict=True)
        for i, (st, yields, slows, follows) in enumerate(flags):
            label = "yield" if yields else "slow_fn" if slows else "follow" if follows else "free"
            if label == st.longitudinal:
                continue
            st.longitudinal = label
            if label != "free":
                fn = bool(yield_fn[i]) if label == "yield" else bool(lead_fused[i])
                gap_i = dist_line[i] if label == "yield" else lead_gap[i]
                self._record(f, i, label, int(w.lane_index[rows[i]]), gap_i, np.nan, lead_v[i], fn)
                self.fn_reactions += int(label == "slow_fn" or (label == "yield" and fn))
        self._lateral(f)

    def _stops(self, f: "_Frame"):
        """Advance each AV's stop phase; returns (yielding, to fused objects only, line distance, holding:
        stopping or stopped at the line)."""
        cfg, k = self.cfg, len(f.states)
        dist_line = f.static["lane_length"] - f.lane_pos
        yielding, yield_fn, holding = np.zeros(k, bool), np.zeros(k, bool), np.zeros(k, bool)
        waiting = [i for i, st in enumerate(f.states) if st.stop_phase in ("approach", "hold")]
        if not waiting:
            return yielding, yield_fn, dist_line, holding
        centre, radius = f.static["junction_xy"], f.static["junction_radius"]
        has = np.isfinite(centre[f.owner, 0]) & ~((f.dx < 0) & f.in_lane)  # not queued behind the AV
        conflict = np.zeros(len(f.owner), bool)
        conflict[has] = approaching_conflict(
            f.xy[has],
            f.vel[has],
            centre[f.owner[has]],
            radius[f.owner[has]],
            search_radius_m=cfg.yield_radius_m,
            window_s=cfg.yield_window_s,
            min_speed_mps=cfg.approach_speed_mps,
        )
        blocked = np.bincount(f.owner[conflict], minlength=k) > 0
        blocked_local = np.bincount(f.owner[conflict & ~f.fused], minlength=k) > 0
        for i in waiting:
            st = f.states[i]
            if st.stop_phase == "approach" and f.v[i] < STOPPED_MPS and dist_line[i] < STOP_ZONE_M:
                st.stop_phase = "hold"
            if st.stop_phase == "hold":
                if blocked[i]:
                    yielding[i], yield_fn[i] = True, not blocked_local[i]
                else:
                    st.stop_phase = "released"
            holding[i] = st.stop_phase != "released"
        return yielding, yield_fn, dist_line, holding

    def _lateral(self, f: "_Frame") -> None:
        """Lane changes the route needs, or MOBIL's incentive on the perceived lanes asks for, made only
        into a gap the perceived target lane offers (MOBIL safety)."""
        w, cfg, k, st_ = self.world, self.cfg, len(f.states), f.static
        lc_until = np.array([st.lc_until_s for st in f.states])
        free = st_["external"] & (f.now_s >= lc_until) & ~f.holding
        if not free.any():
            return
        # a lane serves the route if it needs no change or does so only beyond the look-ahead
        serves = st_["no_change"] | (st_["drivable"] - f.lane_pos[:, None] >= st_["lookahead"])
        need = np.where(serves[:, 1], 0, st_["sign"])
        # side 0: left (+1), side 1: right (-1); a side is valid if the lane exists and the route allows it
        # (columns of serves: the lanes right of, at and left of the AV's)
        to_lane = w.lane_index[f.rows].astype(int) + SIDES
        valid = free & (to_lane >= 0) & (to_lane < st_["n_lanes"]) & ((need == SIDES) | serves[:, [2, 0]].T)
        # only these can want a change: a route need, a leader holding the AV back (a left change gains
        # at most a_free - a_lead), or a lane to its right (keep right)
        gain_left = cfg.lane_change_threshold_mps2 + cfg.keep_right_bias_mps2
        if not (valid & ((need != 0) | (f.a_lead < f.a_free - gain_left) | valid[1])).any():
            for st, n in zip(f.states, need.tolist(), strict=True):
                if n == 0:
                    st.lateral = ""
            return
        g = self._sides(f)
        incentive = np.where(valid, g["incentive"], -np.inf)
        # the side a need asks for, else the one of the larger incentive
        side = np.where(need > 0, 0, np.where(need < 0, 1, incentive.argmax(axis=0)))
        cols = np.arange(k)
        wanted = valid[side, cols] & ((need != 0) | (incentive[side, cols] > 0))
        targets = to_lane[side, cols].tolist()
        per_av = zip(f.states, wanted.tolist(), need.tolist(), side.tolist(), targets, strict=True)
        for i, (st, wants, n, j, target) in enumerate(per_av):
            if not wants:
                if st.lateral and n == 0:
                    st.lateral = ""
                continue
            if g["ok"][j, i]:
                self.bridge.change_lane(f.ids[i], target, cfg.lane_change_hold_s)
                st.lc_until_s, st.lateral = f.now_s + cfg.lane_change_hold_s, ""
                label = "lane_change"
            else:
                label = "lane_change_abort" if g["ok_local"][j, i] else "lane_change_wait"
                if label == st.lateral:
                    continue
                st.lateral = label
            fn = label == "lane_change_abort"
            self.fn_reactions += int(fn)
            self._record(
                f, i, label, target, g["gap_front"][j, i], g["gap_rear"][j, i], g["v_front"][j, i], fn
            )

    def _sides(self, f: "_Frame") -> dict:
        """The perceived lanes left and right of every AV, as (2, k) arrays: gaps, MOBIL incentive, safety."""
        cfg = self.cfg
        # (all / local, side, k) from the slots: 1, 2 left front / rear; 3, 4 right front / rear
        fronts, rears = f.near[:, [1, 3]], f.near[:, [2, 4]]
        # beside the AV a LIDAR sees a flank: the point is near the middle of a vehicle of unknown length
        extra_m = cfg.side_margin_m - cfg.object_margin_m
        gap_front, v_front = f.gap_ext[fronts] - extra_m, f.v_ext[fronts]
        gap_rear = f.gap_ext[rears] - extra_m
        ok = gap_accepted(
            f.v, v_front, gap_front, f.v_ext[rears], gap_rear, f.idm, safe_decel_mps2=cfg.safe_decel_mps2
        )
        a_target = idm_accel(f.v, v_front[0], gap_front[0], f.idm, delta=cfg.idm_delta)
        bias = np.array([[cfg.keep_right_bias_mps2], [-cfg.keep_right_bias_mps2]])  # left needs more gain
        return {
            # MOBIL incentive with politeness 0 and a keep-right bias (Kesting et al. 2007)
            "incentive": a_target - f.a_lead - cfg.lane_change_threshold_mps2 - bias,
            "ok": ok[0],
            "ok_local": ok[1],
            "gap_front": gap_front[0],
            "gap_rear": gap_rear[0],
            "v_front": np.where(fronts[0] >= 0, v_front[0], np.nan),
        }

    def _record(self, f: "_Frame", i, action, target_lane, gap, gap_rear, other_speed, fn) -> None:
        self.counts[action] += 1
        self.table.append(
            t_s=f.now_s,
            av=f.ids[i],
            action=action,
            lane=f.lane_ids[i],
            target_lane=target_lane,
            speed_mps=float(f.v[i]),
            accel_mps2=float(f.accel[i]),
            gap_m=float(gap),
            gap_rear_m=float(gap_rear),
            other_speed_mps=float(other_speed),
            from_fusion=bool(fn),
        )

    def summary(self) -> dict[str, object]:
        c = self.counts
        return {
            "control_avs": self.taken_over,
            "control_follows": c["follow"],
            "control_lane_changes": c["lane_change"],
            "control_lane_change_waits": c["lane_change_wait"],
            "control_lane_change_aborts": c["lane_change_abort"],
            "control_slow_fn": c["slow_fn"],
            "control_yields": c["yield"],
            "control_fn_reactions": self.fn_reactions,
        }
