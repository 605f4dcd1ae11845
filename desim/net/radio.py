"""The radio layer of a run: devices, both DSRC channels, the cellular path and the router.

Connected vehicles and AVs get a DSRC device at departure (AVs and RSUs also a service-channel
radio). BSM Part 1 goes out on the control channel at the `bsm` schedule, superframes (object
lists) on the service channel at the `superframe` schedule, each through the router's policy.
Applications (fusion, issue 4) subscribe with `radio.subscribe(cls, handler)` and only ever see
what was delivered and accepted: handler(receiver_id, message, t_s), message.decoded holding the
decoded payload. RSUs rebroadcast what they receive (RSU -> OBU) and/or forward it to the cloud.

With radio.simulated_bsms (thesis 6.2.2), each AV at its BSM instant also sends, on the same path as
its own BSM, a simulated BSM for every confirmed track of its perception that is neither itself nor
near a vehicle whose real BSM it received lately; `message.simulated` tells handlers which is which.
"""

import itertools
from xml.etree import ElementTree

import libsumo
import numpy as np

from desim import messages
from desim.kernel.env import Priority
from desim.net.cellular import Cellular, table5_model
from desim.net.congestion import CongestionControl
from desim.net.devices import ALTERNATING, CONTINUOUS, DeviceTable
from desim.net.frames import DEAD_ZONE, DELIVERED, QUEUE_DROP, Frame, Message
from desim.net.mac import ChannelMac
from desim.net.medium import Channel, Medium
from desim.net.records import RadioRecords
from desim.net.router import StaleFilter, filter_delivered
from desim.net.zones import Zones
from desim.perception.oracle import OracleObjects
from desim.roles import Role
from desim.sumo.demand import net_file_of
from desim.truth.grading import box_distance_m

CLASS_CHANNEL = {"bsm": "cch", "superframe": "sch"}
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
MODES = {"continuous": CONTINUOUS, "alternating": ALTERNATING}
NO_GEO_REFERENCE = "!"


def georeferenced(sumocfg) -> bool:
    """Whether the configuration's network has a projection (its <location projParameter> is not "!")."""
    for _, element in ElementTree.iterparse(net_file_of(sumocfg)):
        if element.tag == "location":
            return element.get("projParameter", NO_GEO_REFERENCE) != NO_GEO_REFERENCE
    return False


class RadioLayer:
    """Component of a run (see desim.experiment.run.RunContext)."""

    def __init__(self, ctx):
        self.ctx, self.cfg = ctx, ctx.config.radio
        self.kernel, self.world = ctx.kernel, ctx.world
        self.records = RadioRecords(ctx.recorder, self.cfg.pdr_range_m)
        self.devices = DeviceTable(ctx.world)
        self.enabled = self.cfg.enabled
        if self.enabled:
            self._build(ctx)

    def _build(self, ctx) -> None:
        rng, cfg = ctx.kernel.rng, self.cfg
        self.channels = {
            "cch": Channel("cch", cfg.cch, rng.stream("radio.cch")),
            "sch": Channel("sch", cfg.sch, rng.stream("radio.sch")),
        }
        self.medium = Medium(ctx.kernel, self.devices, self.channels, self._dsrc_end)
        self.macs = {
            kind: ChannelMac(
                ctx.kernel,
                self.medium,
                kind,
                rng.stream(f"radio.mac.{kind}"),
                ch.cfg.queue_limit,
                self._queue_drop,
            )
            for kind, ch in self.channels.items()
        }
        self.cellular = Cellular(
            ctx.kernel, cfg.cellular, rng.stream("radio.cellular"), self._cellular_result
        )
        self.holes, self.dead_zones = Zones(cfg.cellular.coverage_holes), Zones(cfg.router.dsrc_dead_zones)
        self.host_latency, self.host_rng = self.cellular.models["host"], rng.stream("radio.host")
        self.relay_rng = rng.stream("radio.rsu")
        self.congestion = CongestionControl(self.channels["cch"]) if cfg.congestion_control else None
        self.stale = StaleFilter()
        self.handlers: dict[str, list] = {"bsm": [], "superframe": []}
        self.objects = next(
            (p for p in ctx.parts if getattr(p, "enabled", False) and hasattr(p, "superframe")), None
        ) or OracleObjects(ctx.world, rng.stream("perception.oracle"))
        self.geo: messages.GeoReference | None = None
        self._msg_ids = itertools.count()
        self._msg_count: dict[str, int] = {}
        self._rsu: dict[int, object] = {}
        self._relayed: set[tuple[int, int, str]] = set()
        for i, rsu in enumerate(cfg.rsus):
            device = self.devices.add(f"rsu{i}", 0.0, True, MODES[cfg.access_rsu], (rsu.x_m, rsu.y_m))
            relay = (rsu.relay_latency or table5_model("rsu_obu")).build()
            self._rsu[device] = (rsu, relay, rsu.backhaul_latency.build())
            for channel in self.channels.values():
                channel.ensure_devices(self.devices.n)
                channel.device_power_dbm[device] = rsu.tx_power_dbm
        ctx.stepper.departure_hooks.append(self._on_departure)
        ctx.stepper.arrival_hooks.append(lambda vid, t_s: self.devices.remove(vid, t_s))
        self.tracker = None
        self._heard: dict[str, dict[int, tuple]] = {}  # AV -> TemporaryID -> (t, x, y, speed, heading, L, W)
        if cfg.simulated_bsms:
            self.tracker = next(
                (p for p in ctx.parts if getattr(p, "enabled", False) and hasattr(p, "local_map")), None
            )
            self.subscribe("bsm", self._heard_real_bsm)
        ctx.schedules.bsm.subscribe(self._send_bsms)
        ctx.schedules.superframe.subscribe(self._send_superframes)

    def subscribe(self, cls: str, handler) -> None:
        """handler(receiver_id, message, t_s) for every accepted delivery of class `cls`."""
        self.handlers[cls].append(handler)

    # -- senders --------------------------------------------------------------------------------

    def _on_departure(self, d) -> None:
        if d.role in (Role.AV, Role.CONNECTED):
            mode = self.cfg.access_av if d.role == Role.AV else self.cfg.access_connected
            self.devices.add(d.vehicle_id, self.kernel.now, d.role == Role.AV, MODES[mode])

    def _geo(self) -> messages.GeoReference:
        """Network origin in lat/lon from SUMO's geo-reference, else the documented default origin."""
        if self.geo is None:
            if georeferenced(self.ctx.config.scenario.sumo_config):
                lon, lat = libsumo.simulation.convertGeo(0.0, 0.0)
                self.geo = messages.GeoReference(lat, lon)
            else:
                self.geo = messages.GeoReference()
        return self.geo

    def _next_count(self, vehicle_id: str) -> int:
        self._msg_count[vehicle_id] = (self._msg_count.get(vehicle_id, -1) + 1) % 128  # J2735 msgCnt
        return self._msg_count[vehicle_id]

    def _send_bsms(self, now: float, rows: np.ndarray) -> None:
        w = self.world
        if self.congestion is not None:
            devices = np.array([self.devices.index[w.ids[r]] for r in rows])
            xy = np.column_stack((w.x_m, w.y_m))
            rows = rows[self.congestion.admit(now, devices, xy[rows], xy)]
        ids = [w.ids[r] for r in rows]
        counts = np.array([self._next_count(v) for v in ids])
        fields = messages.bsm_fields(
            ids,
            w.x_m[rows],
            w.y_m[rows],
            w.heading_rad[rows],
            w.speed_mps[rows],
            w.accel_mps2[rows],
            w.length_m[rows],
            w.width_m[rows],
            now,
            counts,
            self._geo(),
        )
        for i, vid in enumerate(ids):
            message = Message(next(self._msg_ids), "bsm", vid, now, messages.encode_bsm(fields, i))
            self._route(message, self.devices.index[vid], int(rows[i]))
        if self.tracker is not None:
            for row in rows[w.role[rows] == int(Role.AV)]:
                self._send_simulated_bsms(now, int(row))

    def _heard_real_bsm(self, receiver_id: str, message: Message, t_s: float) -> None:
        """Handler: the latest real BSM of each vehicle an AV received (those vehicles are connected)."""
        d = message.decoded
        if message.simulated or d is None or "x_m" not in d:
            return
        row = self.world.index.get(receiver_id)
        if row is not None and self.world.role[row] == int(Role.AV):
            self._heard.setdefault(receiver_id, {})[d["id"]] = messages.heard(d)

    def _simulated_targets(self, now: float, row: int):
        """(track ids, xy, velocity) predicted to now of the AV's confirmed tracks that lie farther than
        SIMULATED_BSM_GATE_M from the AV's own box and from the box of every vehicle whose real BSM it
        received within SIMULATED_BSM_HEARD_S (predicted to now at its speed): thesis 6.2.2."""
        w, av = self.world, self.world.ids[row]
        tracks = self.tracker.local_map(av)
        t_tracks_s = getattr(getattr(self.tracker, "tracks", None), "t_s", None)
        dt_s = 0.0 if t_tracks_s is None else max(now - t_tracks_s, 0.0)
        xy = tracks.xy_m + tracks.vel_mps * dt_s
        keep = tracks.age_s + dt_s <= SIMULATED_BSM_MAX_TRACK_AGE_S
        boxes = [(now, w.x_m[row], w.y_m[row], 0.0, w.heading_rad[row], w.length_m[row], w.width_m[row])]
        boxes += [v for v in self._heard.get(av, {}).values() if now - v[0] <= SIMULATED_BSM_HEARD_S]
        t, x, y, speed, heading, length, width = np.array(boxes, dtype=float).T
        known = np.isfinite(np.column_stack((x, y, speed, heading))).all(axis=1)
        if keep.any() and known.any():
            t, x, y, speed, heading = t[known], x[known], y[known], speed[known], heading[known]
            age_s = now - t
            centres = np.column_stack(
                (x + speed * np.cos(heading) * age_s, y + speed * np.sin(heading) * age_s)
            )
            gap_m = box_distance_m(xy, centres, heading, length[known], width[known])
            keep &= gap_m.min(axis=1) > SIMULATED_BSM_GATE_M
        return tracks.track_ids[keep], xy[keep], tracks.vel_mps[keep]

    def _send_simulated_bsms(self, now: float, row: int) -> None:
        """BSM Part 1 for each non-connected vehicle the AV tracks: position, speed and heading from the
        estimate, the rest "unavailable"; TemporaryID from "<AV>/track<id>" (thesis 6.2.2)."""
        track_ids, xy, vel = self._simulated_targets(now, row)
        if not len(track_ids):
            return
        av = self.world.ids[row]
        names = [f"{av}/track{int(t)}" for t in track_ids]
        speed = np.hypot(vel[:, 0], vel[:, 1])
        heading = np.where(speed >= SIMULATED_BSM_MIN_SPEED_MPS, np.arctan2(vel[:, 1], vel[:, 0]), np.nan)
        unknown = np.full(len(names), np.nan)
        fields = messages.bsm_fields(
            names,
            xy[:, 0],
            xy[:, 1],
            heading,
            speed,
            unknown,
            unknown,
            unknown,
            now,
            np.array([self._next_count(v) for v in names]),
            self._geo(),
        )
        device = self.devices.index[av]
        for i, name in enumerate(names):
            payload = messages.encode_bsm(fields, i)
            message = Message(next(self._msg_ids), "bsm", av, now, payload, simulated_for=name)
            self._route(message, device, row)

    def _send_superframes(self, now: float, rows: np.ndarray) -> None:
        for row in rows:
            vid = self.world.ids[row]
            sf = self.objects.superframe(int(row), now)
            message = Message(
                next(self._msg_ids), "superframe", vid, now, messages.encode_superframe(sf, self._geo())
            )
            self._route(message, self.devices.index[vid], int(row), sf)

    def _in(self, zones: Zones, row: int) -> bool:
        w = self.world
        return bool(zones) and bool(
            zones.contains(
                np.array([[w.x_m[row], w.y_m[row]]]), [w.lane_id[row]], w.lane_pos_m[row : row + 1]
            )[0]
        )

    def _route(self, message: Message, device: int, row: int, superframe=None) -> None:
        policy = getattr(self.cfg.router, message.cls)
        dsrc = policy in ("dsrc", "both", "split")
        cellular = policy in ("cellular", "both", "split")
        if dsrc and self.cfg.router.dead_zone_fallback and self._in(self.dead_zones, row):
            dsrc, cellular = False, True
        if dsrc:
            if policy == "split" and superframe is not None:
                low = messages.low_resolution(superframe, self.cfg.router.split_low_res_objects)
                payload = messages.encode_superframe(low, self._geo())
                self._send_dsrc(
                    Message(
                        message.msg_id,
                        message.cls,
                        message.sender_id,
                        message.t_gen_s,
                        payload,
                        resolution="low",
                        simulated_for=message.simulated_for,
                    ),
                    device,
                )
            else:
                self._send_dsrc(message, device)
        if cellular:
            w = self.world
            self._send_cellular(message, (w.x_m[row], w.y_m[row]), self._in(self.holes, row))

    def _send_dsrc(self, message: Message, device: int) -> None:
        kind = CLASS_CHANNEL[message.cls]
        ac = self.cfg.bsm_ac if message.cls == "bsm" else self.cfg.superframe_ac
        psid = messages.PSID_BSM if message.cls == "bsm" else messages.PSID_SUPERFRAME
        n_bytes = int(
            messages.frame_bytes(
                len(message.payload),
                security=self.cfg.security,
                certificate_bytes=self.cfg.certificate_bytes,
                psid=psid,
            )
        )
        self.macs[kind].enqueue(Frame(message, device, kind, ac, n_bytes, self.kernel.now))

    def _send_cellular(self, message: Message, origin_xy_m, in_hole: bool, uplink=None) -> None:
        """Up to the cloud and down to the vehicles of the class within the relevance radius of origin."""
        w = self.world
        roles = (Role.AV,) if message.cls == "superframe" else (Role.AV, Role.CONNECTED)
        near = (
            np.hypot(w.x_m - origin_xy_m[0], w.y_m - origin_xy_m[1]) <= self.cfg.cellular.relevance_radius_m
        )
        receivers = [
            w.ids[r] for r in np.flatnonzero(w.rows_with_role(*roles) & near) if w.ids[r] != message.sender_id
        ]
        n_bytes = len(message.payload)
        self.records.transmission(
            message, "cellular", 0, self.kernel.now, n_bytes, n_bytes, "dead_zone" if in_hole else "sent"
        )
        self.cellular.send(message, n_bytes, in_hole, receivers, self._cellular_arrival, uplink=uplink)

    # -- receivers ------------------------------------------------------------------------------

    def _queue_drop(self, frame: Frame) -> None:
        channel = self.channels[frame.channel].cfg.number
        self.records.transmission(
            frame.message,
            "dsrc",
            channel,
            self.kernel.now,
            len(frame.message.payload),
            frame.mpdu_bytes,
            "queue_drop",
        )
        self.records.outcome_counts[QUEUE_DROP] += 1

    def _decoder(self, cls: str):
        """Decoder of a class; secMark becomes an absolute time relative to now (J2735: ms in the minute)."""
        geo, now_s = self._geo(), self.kernel.now
        if cls == "bsm":
            return lambda data: messages.decode_bsm(data, geo, now_s)
        return lambda data: messages.decode_superframe(data, geo, now_s)

    def _filter(self, outcome, message, receivers: np.ndarray):
        sender = self.devices.index[message.sender_id]
        return filter_delivered(
            outcome,
            message,
            self._decoder(message.cls),
            self.stale,
            sender,
            receivers,
            decode=bool(self.handlers[message.cls]),
        )

    def _dsrc_end(self, tx, outcome, arrival_s, sinr_db) -> None:
        frame, message = tx.frame, tx.frame.message
        channel = tx.channel.cfg.number
        outcome = self._filter(outcome, message, tx.candidates)
        delivered = np.flatnonzero(outcome == DELIVERED)
        host_s = self.host_latency.sample_s(len(delivered), self.host_rng)
        propagation_s = arrival_s[delivered] - tx.t_end_s
        arrival_s = arrival_s.copy()
        arrival_s[delivered] += host_s
        n_bytes = len(message.payload)
        relay = self.devices.ids[frame.device] if frame.device in self._rsu else ""
        self.records.transmission(
            message, "dsrc", channel, tx.t_start_s, n_bytes, frame.mpdu_bytes, relay=relay
        )
        ids = self.devices.ids
        receivers = [ids[d] for d in tx.candidates.tolist()]
        self.records.receptions(
            message,
            "dsrc",
            channel,
            tx.t_start_s,
            receivers,
            outcome,
            arrival_s,
            n_bytes,
            frame.mpdu_bytes,
            tx.distance_m,
            tx.rx_dbm,
            sinr_db,
            relay=relay,
        )
        self.records.hops(
            message,
            "dsrc",
            "",
            {"access": tx.t_start_s - frame.t_enqueue_s, "airtime": tx.t_end_s - tx.t_start_s},
        )
        if len(delivered):
            hops = {"propagation": propagation_s, "host": np.asarray(host_s, dtype=float)}
            self.records.receiver_hops(message, "dsrc", [receivers[i] for i in delivered], hops)
        for i in delivered:
            device = int(tx.candidates[i])
            if device in self._rsu:
                self._relay(message, device)
            elif self.handlers[message.cls]:
                self._hand_over(message, receivers[i], float(arrival_s[i]))

    def _relay(self, message: Message, device: int) -> None:
        """An RSU got a message: rebroadcast it on DSRC once and/or forward it to the cloud."""
        key = (device, message.msg_id, message.resolution)
        if key in self._relayed:
            return
        self._relayed.add(key)
        rsu, relay_latency, backhaul = self._rsu[device]
        if rsu.rebroadcast:
            delay_s = float(relay_latency.sample_s(1, self.relay_rng)[0])
            self.kernel.at(self.kernel.now + delay_s, Priority.SEND, "rsu.relay").callbacks.append(
                lambda _e: self._send_dsrc(message, device)
            )
        if rsu.to_cloud:
            self._send_cellular(message, (rsu.x_m, rsu.y_m), False, uplink=backhaul)

    def _hand_over(self, message: Message, receiver_id: str, t_s: float) -> None:
        def call(_event):
            for handler in self.handlers[message.cls]:
                handler(receiver_id, message, t_s)

        self.kernel.at(t_s, Priority.DELIVER, "app.deliver").callbacks.append(call)

    def _cellular_result(self, message, receiver_ids, outcome, arrival_s, hops) -> None:
        failed = np.flatnonzero(outcome != DELIVERED)
        if failed.size:
            n_bytes = len(message.payload)
            self.records.receptions(
                message,
                "cellular",
                0,
                self.kernel.now,
                [receiver_ids[i] for i in failed],
                outcome[failed],
                arrival_s[failed],
                n_bytes,
                n_bytes,
            )

    def _cellular_arrival(self, message: Message, receiver_id: str, t_s: float, hops: dict) -> None:
        w = self.world
        row, device = w.index.get(receiver_id), self.devices.index.get(receiver_id)
        outcome = np.array([DELIVERED], dtype=np.int8)
        if row is None or device is None or not self.devices.present[device]:
            outcome[0] = DEAD_ZONE  # the receiver has left the network
        elif (
            self.holes
            and self.holes.contains(
                w.position_at(t_s, np.array([row])), [w.lane_id[row]], w.lane_pos_m[row : row + 1]
            )[0]
        ):
            outcome[0] = DEAD_ZONE
        else:
            outcome = self._filter(outcome, message, np.array([device]))
        host_s = float(self.host_latency.sample_s(1, self.host_rng)[0]) if outcome[0] == DELIVERED else 0.0
        n_bytes = len(message.payload)
        self.records.receptions(
            message,
            "cellular",
            0,
            t_s - sum(hops.values()),
            [receiver_id],
            outcome,
            np.array([t_s + host_s]),
            n_bytes,
            n_bytes,
        )
        if outcome[0] == DELIVERED:
            self.records.hops(message, "cellular", receiver_id, {**hops, "host": host_s})
            if self.handlers[message.cls]:
                self._hand_over(message, receiver_id, t_s + host_s)

    # -- summary --------------------------------------------------------------------------------

    def summary(self) -> dict[str, object]:
        cbr = None
        if self.enabled and self.devices.n:
            presence_s = self.devices.presence_s(self.kernel.now)
            cch = self.channels["cch"]
            cch.ensure_devices(self.devices.n)
            seen = presence_s > 0
            cbr = float(np.mean(cch.busy_s[seen] / presence_s[seen])) if seen.any() else None
        links = self.medium.links_evaluated if self.enabled else 0
        return {**self.records.summary(cbr), "dsrc_links_evaluated": links}
