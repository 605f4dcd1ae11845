"""desim's PDR against ns-3.37's 802.11p on the reference road (benchmarks/validation/ns3_pdr.py), for three
placements of the twin's vehicles (the reference has one of its own): the largest gap over the 50 m bins
from 0 to 1000 m must stay within the issue's 0.05 for both files (measured 2026-12-16: Nakagami
0.015 / 0.009 / 0.014, two-ray 0.041 / 0.014 / 0.042)."""

import json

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
