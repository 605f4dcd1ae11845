"""desim's PDR against ns-3.37's 802.11p on the reference road (benchmarks/validation/ns3_pdr.py): against
the shipped reference for three placements of the twin's vehicles (the reference has one of its own),
and against ns-3.37 run on the twin's own placements (ns3_cases/twin_*). Against the reference: the
largest gap over the 50 m bins from 0 to 1000 m must stay within the issue's 0.05 for both files
(measured 2026-12-16: Nakagami 0.015 / 0.009 / 0.014, two-ray 0.041 / 0.014 / 0.042)."""

import json
from pathlib import Path

import pytest

from benchmarks.validation import ns3_pdr

BOUND = {"logdistance2_nakagami_n100": 0.05, "tworay_n100": 0.05}


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pdr_by_distance_close_to_ns3(tmp_path, seed):
    assert ns3_pdr.main(["--out", str(tmp_path), "--seed", str(seed)]) == 0
    result = json.loads((tmp_path / "pdr_vs_ns3.json").read_text())
    assert set(result["max_abs_diff"]) == set(BOUND)
    for name, worst in result["max_abs_diff"].items():
        assert worst <= BOUND[name], name
    assert all(row["desim_candidates"] > 0 for row in result["bins"])  # every bin really compared


TWIN_CASES = Path(ns3_pdr.__file__).with_name("ns3_cases")


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize(
    ("loss", "stem"), [("tworay", "tworay"), ("logdistance_nakagami", "logdistance2_nakagami")]
)
def test_pdr_by_distance_close_to_ns3_on_the_same_road(tmp_path, seed, loss, stem):
    """The same road in both: ns-3.37 run on the twin's own placements (ns3_cases/twin_*, ns3_road.cc
    --placements from ns3_pdr.py --write-placements) and the twin with every vehicle from the first step,
    as ns-3's nodes; only the draws (start times, fading) differ. Largest gap over the 50 m bins within
    the issue's 0.05 (measured 2026-12-18: two-ray 0.027 / 0.028 / 0.046, Nakagami 0.009 / 0.007 / 0.010;
    ns-3's own placement-to-placement spread is up to 0.073 in two-ray bins, so the test above, on other
    placements, cannot be this tight)."""
    reference = TWIN_CASES / f"twin_{stem}_n100_seed{seed}.json"
    rows = ns3_pdr.compare(
        reference.stem, tmp_path, seed, [], reference, 100, ns3_pdr.loss_settings(loss), all_at_start=True
    )
    compared = [r for r in rows if r["desim_candidates"]]
    assert len(compared) >= 10  # bins out to 500 m and beyond really compared
    assert max(abs(r["diff"]) for r in compared) <= 0.05
