"""The `positions` table: every vehicle's true pose once per second, at the fusion evaluation instants."""

import numpy as np
import pyarrow.parquet as pq

from desim.config import load_scenario
from desim.experiment.run import run_one

MPH80_MPS = 80 * 0.44704  # scenarios/vtypes.add.xml: every type's maxSpeed


def test_positions_once_per_second_at_evaluation_instants(tmp_path):
    config, _ = load_scenario("lane_change/setting1", ["simulation.duration_s=40", "simulation.seed=2"])
    run_one(config, tmp_path / "run")
    pos = pq.read_table(tmp_path / "run" / "positions.parquet").to_pandas()
    vehicles = pq.read_table(tmp_path / "run" / "vehicles.parquet").to_pandas()
    times = np.sort(pos.t_s.unique())
    # whole seconds + fusion.evaluation_delay_s (0.1 s), each second once
    assert np.allclose(times - 0.1, np.round(times - 0.1), atol=1e-6)
    assert np.allclose(np.diff(times), 1.0)
    # at each instant exactly the vehicles in the network: departed before it, not yet arrived
    for t in times[::5]:
        inside = vehicles[(vehicles.depart_s <= t) & (vehicles.arrive_s.isna() | (vehicles.arrive_s > t))]
        assert set(pos[pos.t_s == t].vehicle_id) == set(inside.vehicle_id)
    # one second apart a vehicle moved at most its top speed times one second, and about its speed
    pos = pos.sort_values(["vehicle_id", "t_s"])
    same = pos.vehicle_id.eq(pos.vehicle_id.shift()) & np.isclose(pos.t_s.diff(), 1.0)
    step_m = np.hypot(pos.x_m.diff(), pos.y_m.diff())[same]
    mean_speed = ((pos.speed_mps + pos.speed_mps.shift()) / 2)[same]
    assert len(step_m) > 100 and (step_m <= MPH80_MPS + 1e-6).all()
    assert np.median(np.abs(step_m - mean_speed)) < 0.5


def test_positions_off(tmp_path):
    config, _ = load_scenario(
        "lane_change/setting1",
        ["simulation.duration_s=10", "output.positions=false", "perception.enabled=false"],
    )
    run_one(config, tmp_path / "run")
    assert pq.read_table(tmp_path / "run" / "positions.parquet").num_rows == 0
