"""Real SUMO runs of the built-in scenarios: the run folder contract, determinism, the kernel clock."""

import json
import tomllib

import libsumo
import numpy as np
import pyarrow.parquet as pq
import pytest

from desim.config import ScenarioConfig, load_scenario
from desim.experiment.run import run_one
from desim.roles import Role

FOUNDATION_KEYS = [
    "scenario",
    "seed",
    "sim_time_s",
    "steps",
    "wall_time_s",
    "real_time_factor",
    "vehicles_total",
    "vehicles_av",
    "vehicles_connected",
    "vehicles_legacy",
    "vehicles_bad_sensor",
    "collisions",
]
MPH80_MPS = 80 * 0.44704


def table(folder, name):
    return pq.read_table(folder / f"{name}.parquet").to_pandas()


def test_run_folder_contract(tmp_path):
    config, _ = load_scenario("lane_change/setting1", ["simulation.duration_s=30", "simulation.seed=4"])
    summary = run_one(config, tmp_path / "run")
    folder = tmp_path / "run"
    on_disk = json.loads((folder / "summary.json").read_text())
    assert on_disk == summary
    assert all(k in summary for k in FOUNDATION_KEYS)
    assert summary["steps"] == 300 and summary["sim_time_s"] == pytest.approx(30.0)
    assert summary["ended_by"] == "duration"
    resolved = ScenarioConfig.model_validate(tomllib.loads((folder / "config.resolved.toml").read_text()))
    assert resolved.simulation.seed == 4 and resolved.simulation.duration_s == 30
    vehicles = table(folder, "vehicles")
    assert len(vehicles) == summary["vehicles_total"] > 0
    assert (vehicles.role == "av").sum() == summary["vehicles_av"]
    assert (vehicles.role == "legacy").sum() == summary["vehicles_legacy"]
    assert vehicles.bad_sensor.sum() == summary["vehicles_bad_sensor"]
    assert (vehicles.depart_s <= 30.0).all()
    assert list(table(folder, "collisions").columns)[:3] == ["time_s", "collider", "victim"]
    assert not list(tmp_path.glob(".*incomplete*"))


def digest(folder):
    tables = {p.name: pq.read_table(p).to_pandas().to_csv() for p in sorted(folder.glob("*.parquet"))}
    summary = json.loads((folder / "summary.json").read_text())
    return tables, {k: v for k, v in summary.items() if k not in ("wall_time_s", "real_time_factor")}


def test_same_seed_same_outputs_different_seed_different_traffic(tmp_path):
    runs = {}
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        config, _ = load_scenario(
            "intersection/setting1", [f"simulation.seed={seed}", "simulation.duration_s=120"]
        )
        run_one(config, tmp_path / name)
        runs[name] = digest(tmp_path / name)
    assert runs["a"] == runs["b"]
    assert (tmp_path / "a/routes.rou.xml").read_text() == (tmp_path / "b/routes.rou.xml").read_text()
    assert runs["a"][0]["vehicles.parquet"] != runs["c"][0]["vehicles.parquet"]
    assert (tmp_path / "a/routes.rou.xml").read_text() != (tmp_path / "c/routes.rou.xml").read_text()


class Probe:
    """A test component: checks the World against libsumo at every step and records schedule calls."""

    def __init__(self, ctx):
        self.ctx, self.max_speed_mps, self.mismatch_m, self.clock_error_s = ctx, 0.0, 0.0, 0.0
        named = {name: getattr(ctx.schedules, name) for name in ("sensing", "bsm", "superframe")}
        self.calls = {name: [] for name in named}
        ctx.stepper.step_hooks.append(self.on_step)
        for name, schedule in named.items():
            schedule.subscribe(
                lambda t, rows, name=name: self.calls[name].append((t, self.ids(rows), self.roles(rows)))
            )

    def roles(self, rows):
        return set(self.ctx.world.role[rows].tolist())

    def ids(self, rows):
        return [self.ctx.world.ids[r] for r in rows]

    def on_step(self, data):
        w = self.ctx.world
        self.clock_error_s = max(self.clock_error_s, abs(libsumo.simulation.getTime() - self.ctx.kernel.now))
        if w.n:
            self.max_speed_mps = max(self.max_speed_mps, float(w.speed_mps.max()))
            front = np.array([libsumo.vehicle.getPosition(v) for v in w.ids])
            rebuilt = np.column_stack(
                (
                    w.x_m + 0.5 * w.length_m * np.cos(w.heading_rad),
                    w.y_m + 0.5 * w.length_m * np.sin(w.heading_rad),
                )
            )
            self.mismatch_m = max(self.mismatch_m, float(np.abs(front - rebuilt).max()))


def test_kernel_clock_world_and_schedules_in_a_full_lane_change_run(tmp_path):
    config, _ = load_scenario("lane_change/setting1", ["roles.connected_share=0.25"])
    probes = []
    summary = run_one(
        config, tmp_path / "run", components=(lambda ctx: probes.append(Probe(ctx)) or probes[-1],)
    )
    probe = probes[0]
    assert summary["ended_by"] == "all_vehicles_left" and summary["vehicles_total"] == 50
    assert summary["steps"] == round(summary["sim_time_s"] / 0.1)
    assert probe.clock_error_s < 1e-9  # t_k = k * 0.1 s in SUMO and in the kernel
    assert probe.mismatch_m < 1e-6  # World centre + half a length along the heading = SUMO's front
    assert 20.0 < probe.max_speed_mps <= MPH80_MPS + 1e-6  # nobody above 80 mph (thesis 4.1.2)
    vehicles = table(tmp_path / "run", "vehicles")
    assert vehicles.arrive_s.notna().all()
    sensing, bsm, superframe = probe.calls["sensing"], probe.calls["bsm"], probe.calls["superframe"]
    assert all(roles == {int(Role.AV)} for _, _, roles in sensing + superframe)
    assert all(roles <= {int(Role.AV), int(Role.CONNECTED)} for _, _, roles in bsm)
    assert {int(Role.CONNECTED), int(Role.AV)} <= set().union(*(r for _, _, r in bsm))
    assert all(abs(t * 10 - round(t * 10)) < 1e-6 for t, _, _ in sensing)  # on the 100 ms grid
    # each AV at its own phase (superframe_phase "random"), then every whole second
    senders = {vid for _, ids, _ in superframe for vid in ids}
    assert len({t % 1.0 for t, _, _ in superframe}) > 1
    for vid in senders:
        times = [t for t, ids, _ in superframe if vid in ids]
        assert all(abs(b - a - 1.0) < 1e-6 for a, b in zip(times, times[1:], strict=False))
    # 10 Hz BSMs: each connected vehicle sends about 10 per second it spends in the network.
    n_bsm_slots = sum(len(rows) for _, rows, _ in bsm)
    connected = vehicles[vehicles.role.isin(["av", "connected"])]
    expected = float(((connected.arrive_s - connected.depart_s) * 10).sum())
    assert abs(n_bsm_slots - expected) <= 2 * len(connected)
    phases = {round(t % 0.1, 4) for t, _, _ in bsm}
    assert len(phases) > 5  # per-vehicle phase offsets, not one synchronised burst


def intersection_run(folder, stop_runner_share: float, *overrides: str) -> dict:
    """Summary of an intersection setting-1 run (seed 3) with that share of stop runners."""
    config, _ = load_scenario(
        "intersection/setting1",
        [f"traffic.stop_runner_share={stop_runner_share}", "simulation.seed=3", *overrides],
    )
    return run_one(config, folder)


def test_stop_runners_cause_junction_collisions(tmp_path):
    summary = intersection_run(tmp_path / "run", 0.5)
    assert summary["vehicles_stop_runner"] > 10
    assert summary["collisions"] >= 1
    collisions = table(tmp_path / "run", "collisions")
    assert len(collisions) == summary["collisions"]
    assert collisions.lane.str.startswith(":c_").all()  # inside the junction
    # SUMO's SSM device: runners make conflicts (TTC below 3 s); a crash is a conflict whose last TTC
    # sample before impact is within a step of 0 (0.1 s step, speeds <= 15 m/s: under half a second)
    conflicts = table(tmp_path / "run", "conflicts")
    assert summary["conflicts"] >= summary["collisions"] and summary["min_ttc_s"] < 0.5
    assert (conflicts.min_ttc_s < 3.0).all() and not (tmp_path / "run" / "ssm.xml").exists()


def test_stoppers_cause_no_collisions(tmp_path):
    # the same demand without runners (a test of its own, so that the two runs can go to both cores), over
    # the 300 s departure window: every one of the 50 vehicles has departed, most have crossed
    summary = intersection_run(tmp_path / "run", 0.0, "simulation.duration_s=300")
    assert summary["vehicles_stop_runner"] == 0 and summary["collisions"] == 0


def test_trace_table_when_asked(tmp_path):
    config, _ = load_scenario("lane_change/setting1", ["output.trace=true", "simulation.duration_s=2"])
    run_one(config, tmp_path / "run")
    trace = table(tmp_path / "run", "trace")
    steps = trace[trace.label == "sumo.step"]
    assert len(steps) == 20 and np.allclose(steps.time_s, np.arange(1, 21) * 0.1)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name", ["lane_change/setting2", "lane_change/setting3", "intersection/setting2", "intersection/setting3"]
)
def test_built_in_settings_run_to_completion(name, tmp_path):
    # Each setting's own file and role shares at the settings' rate (one departure every 6 s, the same
    # traffic on the road) for part of its window, whose full runs were 95-343 s each of the suite's
    # critical path: setting 2 at 60 vehicles over 360 s, setting 3 (twice the AV share) at 40 over 240 s,
    # demands at which 10 % of AVs with bad sensors are two (of 15 or 20), where setting 1's 5 % would be one.
    vehicles = 60 if name.endswith("setting2") else 40
    config, _ = load_scenario(name, [f"demand.vehicles={vehicles}", f"demand.depart_window_s={6 * vehicles}"])
    summary = run_one(config, tmp_path / "run")
    assert summary["ended_by"] == "all_vehicles_left"
    assert summary["vehicles_total"] == config.demand.vehicles
    assert summary["vehicles_av"] == int(np.floor(config.roles.av_share * config.demand.vehicles + 0.5))
    assert summary["vehicles_bad_sensor"] == 2
