"""desim's time-to-collision conflicts (truth.conflicts = "ttc", desim.truth.ttc) against SUMO's own SSM
device (truth.conflicts = "ssm") on the same runs: which truth finds the conflicts does not change the
traffic, so both see the same trajectories. Pairs of vehicles with a conflict (TTC below 3 s) and their
minimum TTC are compared: on a highway with a hard brake (the EEBL study) and in a generated city grid
with traffic lights (crossing, merging and following conflicts). The radio and perception are off: the
conflicts are the traffic's, and neither changes it here (the EEBL study without its application; the
grid under SUMO's drivers alone)."""

import pandas as pd
import pytest

from desim.config import load_scenario
from desim.experiment.run import run_one
from tests.integration.test_real_sumo import SUMO_BIN, random_trips, sh

GRID_CFG = """<configuration>
    <input><net-file value="grid.net.xml"/><route-files value="grid.rou.xml"/></input>
    <time><end value="150"/></time>
</configuration>
"""


def conflict_pairs(scenario, folder, *overrides) -> dict[str, pd.Series]:
    """Each mode's minimum TTC per vehicle pair with a conflict (pairs as sorted id tuples)."""
    out = {}
    for mode in ("ttc", "ssm"):
        config, _ = load_scenario(scenario, [f"truth.conflicts='{mode}'", *overrides])
        run_one(config, folder / mode)
        rows = pd.read_parquet(folder / mode / "conflicts.parquet")
        rows["pair"] = [tuple(sorted(p)) for p in zip(rows.ego, rows.foe, strict=True)]
        out[mode] = rows.groupby("pair").min_ttc_s.min()
    return out


@pytest.mark.slow
def test_highway_hard_brake_conflicts_match_sumo_ssm(tmp_path):
    pairs = conflict_pairs("scenarios/studies/eebl.toml", tmp_path, "radio.enabled=false")  # no EEBL app
    ours, ssm = pairs["ttc"], pairs["ssm"]
    common = ours.index.intersection(ssm.index)
    assert len(ssm) >= 5 and len(common) >= 0.9 * len(ssm) and len(common) >= 0.9 * len(ours)  # 10 / 10 / 10
    assert (ours[common] - ssm[common]).abs().median() < 0.02  # measured 3 ms (SSM writes 2 decimals)


@pytest.mark.slow
def test_city_grid_conflicts_match_sumo_ssm(tmp_path):
    folder = tmp_path / "grid"
    folder.mkdir()
    sh(SUMO_BIN / "netgenerate", "--grid", "--grid.number", 4, "--grid.length", 150,
       "--default-junction-type", "traffic_light", "-o", "grid.net.xml", cwd=folder)  # fmt: skip
    random_trips("grid.net.xml", "grid.rou.xml", "-e", 150, "-p", 0.5, "--seed", 5, cwd=folder)
    (folder / "grid.sumocfg").write_text(GRID_CFG)
    pairs = conflict_pairs(
        folder / "grid.sumocfg", tmp_path, "radio.enabled=false", "perception.enabled=false"
    )
    ours, ssm = pairs["ttc"], pairs["ssm"]
    # SSM gives TTC 0 (its "collision") to some pairs that never touch, both counted inside a conflict area
    # while queued through a junction (202 of 2,182 rows in a 300 s run, no collision): compared without
    ssm_moving = ssm[ssm > 0.05]
    common = ours.index.intersection(ssm.index)
    assert len(ssm_moving) > 200
    assert len(ours.index.intersection(ssm_moving.index)) >= 0.95 * len(ssm_moving)  # 99.5 % of 396
    assert len(common) >= 0.85 * len(ours)  # 88 % of our 461 are SSM's too (300 s: 91 %)
    assert (ours[common] - ssm[common]).abs().median() < 0.02  # 3 ms
