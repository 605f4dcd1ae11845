"""Real SUMO runs of setting 1: the confirmed tracks' 95 % ellipses hold the true vehicle centres 90-98 %
of the time (desim.truth.consistency; issue 12)."""

import pytest

from desim.config import load_scenario
from desim.experiment.run import run_one


@pytest.mark.parametrize(
    ("scenario", "most_pct"),
    [
        ("lane_change/setting1", 98.0),  # measured 96.3 % (seed 1, 2026-12-17, manoeuvre noise level)
        pytest.param("intersection/setting1", 98.0, marks=pytest.mark.slow),  # measured 97.6 %
    ],
)
def test_setting1_track_covariances_are_honest(tmp_path, scenario, most_pct):
    config, _ = load_scenario(scenario)
    summary = run_one(config, tmp_path / "run")
    assert summary["track_consistency_samples"] > 1000
    assert 90.0 <= summary["track_ellipse95_pct"] <= most_pct
