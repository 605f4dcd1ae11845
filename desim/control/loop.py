"""AutonomousControl: AVs drive on their own perceived world, every AV at once at each LIDAR frame.

At each frame of the `sensing` schedule (10 Hz, right after Perception updated the tracks; with the
default 0.1 s step that is every SUMO step), every AV under control
- perceives its confirmed local tracks plus the objects it took from the fused map (perceived.py),
  placed in its own frame and lanes (neighbours.py);
- stops at the line of a stop-controlled junction and yields there (stops.py);
- follows by IDM with its vehicle type's SUMO parameters, commanded with setSpeed (longitudinal.py;
  SUMO's checks off: bridge.AV_SPEED_MODE);
- changes lanes when its route or MOBIL asks and the perceived gap is safe (lateral.py).
Objects from fusion act like local ones; a reaction only they cause (braking harder than the local map
alone would, a lane change the local map alone would make, a yield to fused objects only) is an FN
reaction. Reactions go to the `control` table when an AV's state changes (records.py).

SUMO drives an AV for control.takeover_delay_s after departure (its tracks need 3 frames); connected
and legacy vehicles stay under SUMO. The run wires control in only when control and perception are
both on; with fusion off (corrections None) the AV drives on its local map.
"""

from collections.abc import Mapping

import numpy as np

from desim.config import ControlSection
from desim.control.lateral import lateral_reactions
from desim.control.longitudinal import accelerations, longitudinal_reactions
from desim.control.neighbours import find_neighbours
from desim.control.perceived import perceive
from desim.control.records import CONTROL_SCHEMA, ReactionLog
from desim.control.state import AvState, Step, TypeParams
from desim.control.statics import ControlStatics, build_statics
from desim.control.stops import advance_stops
from desim.fusion.records import Correction
from desim.perception.pipeline import Perception
from desim.recorder import Table
from desim.roles import Role
from desim.sumo.bridge import SumoBridge
from desim.sumo.stepper import Departure
from desim.world import World

__all__ = ["CONTROL_SCHEMA", "AutonomousControl"]


class AutonomousControl:
    """Drives the AVs on their perceived world; see the module docstring. The run wires `on_departure`,
    `on_arrival` (stepper hooks) and `on_frame` (the sensing schedule)."""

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
        """table: the run's `control` table (CONTROL_SCHEMA); period_s: of the sensing schedule, how long
        a commanded speed holds; corrections: fusion's live AV id -> Correction, None with fusion off."""
        self.cfg, self.world, self.bridge = cfg, world, bridge
        self.period_s = period_s
        self.perception, self.corrections, self.fusion_window_s = perception, corrections, fusion_window_s
        self.log = ReactionLog(table)
        self.avs: dict[str, AvState] = {}
        self.lanes: dict[str, dict] = {}
        """Lane id -> SumoBridge.lane_info, asked once per lane."""
        self.taken_over = 0
        self._statics_key: tuple | None = None
        self._statics: ControlStatics | None = None

    def on_departure(self, departure: Departure) -> None:
        """Keep a departing AV (SUMO drives it until the takeover delay has passed)."""
        if departure.role == Role.AV:
            params = TypeParams(**self.bridge.driver_params(departure.vehicle_id))
            self.avs[departure.vehicle_id] = AvState(params, departure.t_s, departure.stop_runner)

    def on_arrival(self, vehicle_id: str, t_s: float) -> None:
        """Forget a vehicle that left the network."""
        self.avs.pop(vehicle_id, None)

    def on_frame(self, now_s: float, rows: np.ndarray) -> None:
        """One control step of the AVs at World rows `rows` (the sensing schedule's members)."""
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
                lane_id = w.lane_id[r]
                if st.lane_id != lane_id:
                    self._enter_lane(vid, st, lane_id)
                chosen.append((r, vid, st, lane_id))
        if chosen:
            self._control(self._step(now_s, chosen))

    def summary(self) -> dict[str, object]:
        """The run summary's control keys (zeros when control never ran)."""
        return self.log.summary(self.taken_over)

    def _lane(self, lane_id: str) -> dict:
        info = self.lanes.get(lane_id)
        if info is None:
            info = self.lanes[lane_id] = self.bridge.lane_info(lane_id)
        return info

    def _enter_lane(self, vid: str, st: AvState, lane_id: str) -> None:
        st.lane_id = lane_id
        st.best_lanes = {} if lane_id.startswith(":") else self.bridge.best_lanes(vid)
        st.stop_phase = "approach" if self._lane(lane_id)["stop"] and not st.stop_runner else ""

    def _step(self, now_s: float, chosen: list) -> Step:
        """The chosen (row, id, state, lane id) of the AVs under control, with what the World says of them."""
        w = self.world
        rows, ids, states, lane_ids = zip(*chosen, strict=True)
        rows = np.array(rows, dtype=int)
        return Step(
            now_s=now_s,
            rows=rows,
            ids=ids,
            states=states,
            lane_ids=lane_ids,
            lane_pos_m=w.lane_pos_m[rows],
            v_mps=w.speed_mps[rows],
            xy_m=np.array((w.x_m[rows], w.y_m[rows])).T,
            heading_rad=w.heading_rad[rows],
        )

    def _statics_of(self, step: Step) -> ControlStatics:
        """The step's statics, rebuilt only when its AVs or one of their lanes changed."""
        key = (step.ids, step.lane_ids)
        if self._statics_key != key:
            lanes = [self._lane(lane_id) for lane_id in step.lane_ids]
            self._statics = build_statics(
                self.cfg,
                step.states,
                step.lane_ids,
                lanes,
                length_m=self.world.length_m[step.rows],
                lane_index=self.world.lane_index[step.rows],
            )
            self._statics_key = key
        return self._statics

    def _control(self, step: Step) -> None:
        cfg = self.cfg
        statics = self._statics_of(step)
        perceived = perceive(
            step.ids,
            step.now_s,
            perception=self.perception,
            corrections=self.corrections,
            window_s=self.fusion_window_s,
        )
        near = find_neighbours(perceived, step, statics, cfg.object_margin_m)
        stops = advance_stops(step, statics, perceived, near, cfg)
        long = accelerations(step, statics, near, stops, cfg.idm_delta)
        self.bridge.set_speeds(step.ids, np.maximum(step.v_mps + long.accel * self.period_s, 0.0))
        longitudinal = longitudinal_reactions(step, statics, long, stops, perceived.from_fusion)
        self.log.add(step, long.accel, longitudinal)
        lateral = lateral_reactions(step, statics, near, long, stops.holding, cfg)
        for r in lateral:
            if r.action == "lane_change":
                self.bridge.change_lane(step.ids[r.av_index], r.target_lane, cfg.lane_change_hold_s)
        self.log.add(step, long.accel, lateral)
