"""desim's PDR against ns-3.37's 802.11p on the reference road (benchmarks/validation/ns3_pdr.py): within
0.05 in every 50 m bin from 0 to 1000 m, for both reference files (LogDistance + Nakagami, two-ray)."""

import json

import pytest

from benchmarks.validation import ns3_pdr


@pytest.mark.slow
def test_pdr_by_distance_within_five_hundredths_of_ns3(tmp_path):
    assert ns3_pdr.main(["--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "pdr_vs_ns3.json").read_text())
    assert set(result["max_abs_diff"]) == {"logdistance2_nakagami_n100", "tworay_n100"}
    for name, worst in result["max_abs_diff"].items():
        assert worst <= 0.05, name
    assert all(row["desim_candidates"] > 0 for row in result["bins"])  # every bin really compared
