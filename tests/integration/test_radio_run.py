"""The radio layer in real SUMO runs: message records, paths, coverage holes, stale copies, deliveries."""

import numpy as np
import pyarrow.parquet as pq
import pytest

from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.geometry import box_distance_m
from desim.net import frames
from desim.roles import Role

RADIO_KEYS = [
    "bsm_tx",
    "bsm_rx",
    "pdr_cch",
    "superframe_tx",
    "superframe_rx",
    "pdr_sch",
    "cbr_cch_mean",
    "latency_cch_p50_ms",
    "latency_cch_p99_ms",
    "cellular_tx",
    "cellular_rx",
    "latency_cellular_p50_ms",
]
OUTCOMES = set(frames.OUTCOMES)
EVERYWHERE = "{x_min_m = -1e9, x_max_m = 1e9}"


def run(tmp_path, *overrides, name="run", components=()):
    # every reception recorded: the tests compare the per-receiver rows with the summary's counts
    config, _ = load_scenario(
        "lane_change/setting1",
        ["simulation.duration_s=40", "roles.connected_share=0.3", "output.receptions='all'", *overrides],
    )
    summary = run_one(config, tmp_path / name, components=components)
    return summary, pq.read_table(tmp_path / name / "messages.parquet").to_pandas()


class Listener:
    """An application: counts what the radio hands over."""

    def __init__(self, ctx):
        self.got = []
        radio = ctx.radio
        radio.subscribe(
            "superframe", lambda receiver, message, t_s: self.got.append((receiver, message, t_s))
        )


def test_default_radio_records_and_summary(tmp_path):
    summary, m = run(tmp_path)
    assert all(k in summary for k in RADIO_KEYS)
    tx, rx = m[m.event == "tx"], m[m.event == "rx"]
    assert summary["bsm_tx"] == ((tx.cls == "bsm") & (tx.path == "dsrc") & (tx.outcome == "sent")).sum() > 0
    assert summary["bsm_rx"] == ((rx.cls == "bsm") & (rx.outcome == "delivered")).sum()
    assert set(rx.outcome) <= OUTCOMES
    assert (tx[tx.cls == "bsm"].channel == 178).all() and (tx[tx.cls == "superframe"].channel == 172).all()
    delivered = rx[rx.outcome == "delivered"]
    assert (delivered.t_arrival_s >= delivered.t_start_s).all()
    assert np.allclose(delivered.latency_s, delivered.t_arrival_s - delivered.t_gen_s)
    assert 0.0 <= summary["pdr_cch"] <= 1.0 and 0.0 < summary["cbr_cch_mean"] < 1.0
    assert summary["latency_cch_p50_ms"] <= summary["latency_cch_p99_ms"]
    assert summary["simulated_bsm_tx"] == 0 and not m.simulated.any()  # simulated BSMs are off by default
    # BSMs: ~10 per second per connected vehicle (AVs included) in the network
    vehicles = pq.read_table(tmp_path / "run/vehicles.parquet").to_pandas()
    connected = vehicles[vehicles.role.isin(["av", "connected"])]
    seconds = (connected.arrive_s.fillna(40.0) - connected.depart_s).sum()
    generated = tx[tx.cls == "bsm"].msg_id.nunique()
    assert abs(generated - 10 * seconds) <= 2 * len(connected)
    # superframes grow with the number of objects they carry
    sf = tx[tx.cls == "superframe"]
    assert sf.payload_bytes.nunique() > 1 and (sf.frame_bytes > sf.payload_bytes).all()


def test_cellular_path_and_a_coverage_hole_over_everything(tmp_path):
    summary, m = run(
        tmp_path, "radio.router.superframe='cellular'", "radio.cellular.relevance_radius_m=5000", name="open"
    )
    assert summary["cellular_tx"] > 0 and summary["cellular_rx"] > 0 and summary["superframe_tx"] == 0
    assert summary["latency_cellular_p50_ms"] > 0
    summary, m = run(
        tmp_path,
        "radio.router.superframe='cellular'",
        "radio.cellular.relevance_radius_m=5000",
        f"radio.cellular.coverage_holes=[{EVERYWHERE}]",
        name="hole",
    )
    rx = m[(m.event == "rx") & (m.path == "cellular")]
    assert summary["cellular_rx"] == 0 and len(rx) > 0 and (rx.outcome == "dead_zone").all()


def test_redundant_copies_are_dropped_as_stale(tmp_path):
    summary, m = run(tmp_path, "radio.router.bsm='both'")
    rx = m[(m.event == "rx") & (m.cls == "bsm")]
    assert (rx.outcome == "stale").sum() > 0
    accepted = rx[rx.outcome == "delivered"]
    assert not accepted.duplicated(["msg_id", "receiver"]).any()  # one accepted copy per receiver


def test_split_sends_low_resolution_over_dsrc_and_full_over_cellular(tmp_path):
    listeners = []
    summary, m = run(
        tmp_path,
        "radio.router.superframe='split'",
        "radio.router.split_low_res_objects=2",
        "radio.cellular.relevance_radius_m=5000",
        "simulation.duration_s=150",
        components=(lambda ctx: listeners.append(Listener(ctx)) or listeners[-1],),
    )
    tx = m[(m.event == "tx") & (m.cls == "superframe")]
    assert set(tx[tx.path == "dsrc"].resolution) == {"low"} and set(tx[tx.path == "cellular"].resolution) == {
        "full"
    }
    got = listeners[0].got
    low = [msg for _, msg, _ in got if msg.resolution == "low"]
    assert low and all(len(msg.decoded.object_ids) <= 2 for msg in low)
    # the application sees exactly the accepted deliveries, no more
    rx = m[(m.event == "rx") & (m.cls == "superframe")]
    assert len(got) == (rx.outcome == "delivered").sum()
    for receiver, msg, t_s in got:
        assert msg.decoded is not None and t_s >= msg.t_gen_s and receiver != msg.sender_id


def test_dead_zone_fallback_moves_dsrc_traffic_to_cellular(tmp_path):
    summary, _ = run(tmp_path, f"radio.router.dsrc_dead_zones=[{EVERYWHERE}]")
    assert summary["bsm_tx"] == 0 and summary["superframe_tx"] == 0 and summary["cellular_tx"] > 0


@pytest.mark.parametrize("access", ["alternating"])
def test_alternating_access_loses_frames_to_channel_intervals(tmp_path, access):
    summary, m = run(tmp_path, f"radio.access_connected='{access}'", f"radio.access_av='{access}'")
    rx = m[m.event == "rx"]
    starts = m[(m.event == "tx") & (m.cls == "bsm")].t_start_s % 0.1
    assert (starts >= 0.004 - 1e-9).all() and (starts <= 0.05 + 1e-9).all()  # CCH interval after its guard
    assert summary["bsm_tx"] > 0 and set(rx.outcome) <= OUTCOMES


def test_rsu_rebroadcasts_once_and_forwards_to_the_cloud(tmp_path):
    rsu = "{x_m = 1600.0, y_m = 150.0, rebroadcast = true, to_cloud = true}"
    summary, m = run(tmp_path, f"radio.rsus=[{rsu}]", "simulation.duration_s=90")
    relayed = m[(m.event == "tx") & (m.relay == "rsu0")]
    assert len(relayed) > 0 and not relayed.duplicated(["msg_id", "resolution"]).any()  # once per message
    direct = m[(m.event == "tx") & (m.relay == "") & (m.path == "dsrc")]
    assert set(relayed.msg_id) <= set(direct.msg_id)  # it only relays what vehicles sent
    gen = direct.drop_duplicates("msg_id").set_index("msg_id").t_start_s
    assert (relayed.t_start_s.values > gen.loc[relayed.msg_id].values).all()
    assert summary["cellular_tx"] > 0  # the backhaul path to the cloud
    rx = m[(m.event == "rx") & (m.relay == "rsu0")]
    assert len(rx) > 0 and set(rx.outcome) <= OUTCOMES


class SimulatedBsmProbe:
    """An application: for each delivered simulated BSM, the distance from its decoded position to the
    nearest vehicle box (other than the sender) in SUMO's World at the send time."""

    def __init__(self, ctx):
        self.world, self.got, self.real = ctx.world, [], 0
        radio = ctx.radio
        radio.subscribe("bsm", self.on_bsm)

    def on_bsm(self, receiver, message, t_s):
        if not message.simulated:
            self.real += 1
            return
        w, d = self.world, message.decoded
        xy = w.position_at(message.t_gen_s)
        gap = box_distance_m(np.array([[d["x_m"], d["y_m"]]]), xy, w.heading_rad, w.length_m, w.width_m)[0]
        gap[w.index[message.sender_id]] = np.inf
        nearest = int(np.argmin(gap))
        self.got.append((message.sender_id, float(gap[nearest]), int(w.role[nearest]), d))


def test_simulated_bsms_are_sent_by_avs_for_the_non_connected_vehicles_they_track(tmp_path):
    probes = []
    summary, m = run(
        tmp_path,
        "radio.simulated_bsms=true",
        "simulation.duration_s=80",
        components=(lambda ctx: probes.append(SimulatedBsmProbe(ctx)) or probes[-1],),
    )
    vehicles = pq.read_table(tmp_path / "run/vehicles.parquet").to_pandas().set_index("vehicle_id")
    tx = m[m.event == "tx"]
    sim_tx = tx[tx.simulated]
    assert len(sim_tx) == summary["simulated_bsm_tx"] > 0
    assert (sim_tx.cls == "bsm").all() and (sim_tx.channel == 178).all()
    assert set(vehicles.role[sim_tx.sender]) == {"av"}  # only AVs send them
    # the real-BSM keys count real BSMs only
    assert summary["bsm_tx"] == ((tx.cls == "bsm") & ~tx.simulated & (tx.path == "dsrc")).sum()
    rx = m[(m.event == "rx") & m.simulated]
    assert summary["simulated_bsm_rx"] == (rx.outcome == "delivered").sum() > 0
    # handlers see them marked, with what was delivered
    got = probes[0].got
    assert len(got) == summary["simulated_bsm_rx"] and probes[0].real == summary["bsm_rx"]
    gap_m = np.array([g for _, g, _, _ in got])
    # the estimate lies on (or next to) a real vehicle, and that vehicle is a non-connected one; tracks
    # estimate the vehicle's centre behind the visible face (desim.perception.centre): all 488 deliveries
    # lie within 3 m of a box (median 0, max 2.73 m) and every nearest box is a non-connected vehicle's
    # (measured 2026-12-17 with the class-and-aspect centre model; a side fragment the segmentation split
    # off was placed 3-4 m beyond its car before partial views were modelled; this bound was 84 % before)
    assert np.median(gap_m) <= 1.0 and np.mean(gap_m <= 3.0) >= 0.98
    assert np.mean([role == Role.LEGACY for _, _, role, _ in got]) >= 0.95
    d = got[0][3]
    assert np.isnan(d["accel_mps2"]) and d["length_m"] == 0.0 and d["width_m"] == 0.0  # "unavailable"


def _with_and_without_journal(tmp_path, monkeypatch, overrides):
    """The run with quiet frames journaled and again with every frame's end in Python: the journal's
    frames per engine at each completion, and both runs' manifests (tests.golden)."""
    from desim.net.dsrc_reception import DsrcReception
    from tests.golden.golden import manifest

    journaled, complete = [], DsrcReception.complete

    def counted(self):
        journaled.append([engine.journal_frames for engine in self.engines])
        complete(self)

    config, _ = load_scenario("lane_change/setting1", overrides)
    monkeypatch.setattr(DsrcReception, "complete", counted)
    run_one(config, tmp_path / "quiet")
    monkeypatch.setattr(DsrcReception, "defer_from", lambda self, engines: None)
    run_one(config, tmp_path / "python")
    return journaled, manifest(tmp_path / "quiet"), manifest(tmp_path / "python")


def test_quiet_frames_completed_in_bulk_give_the_same_run(tmp_path, monkeypatch):
    """BSM frames nobody receives end in the channel engine's journal and are completed in bulk
    (desim.net.dsrc_reception): every table and the summary are those of the same run with each frame's
    end in Python, here with BSMs on both paths too (their cellular copies stale-filtered and timed at
    the host between the journaled ones) and vehicles leaving, at the sampled record level."""
    overrides = [
        "simulation.duration_s=40",
        "roles.connected_share=0.3",
        "radio.router.bsm='both'",
        "radio.cellular.loss_probability=0.05",
        "output.receptions='sample'",
    ]
    journaled, quiet, python = _with_and_without_journal(tmp_path, monkeypatch, overrides)
    assert sum(map(sum, journaled)) > 500  # frames went through the journal
    assert quiet == python


def test_quiet_frames_of_both_channels_are_recorded_in_end_order(tmp_path, monkeypatch):
    """With perception off nobody receives the (oracle) superframes either: both channels' engines
    journal their frames, completed together in end order across the two journals; every table and the
    summary are those of the same run with each frame's end in Python."""
    overrides = [
        "simulation.duration_s=60",
        "roles.connected_share=0.3",
        "roles.av_share=0.5",
        "perception.enabled=false",
        "output.receptions='sample'",
    ]
    journaled, quiet, python = _with_and_without_journal(tmp_path, monkeypatch, overrides)
    assert any(all(n > 0 for n in counts) for counts in journaled)  # completions with both channels' frames
    assert quiet == python
