"""The golden runs (tests/golden/golden.py) give the outputs of the saved reference."""

import pytest

from tests.golden import golden


@pytest.mark.slow
@pytest.mark.parametrize("name", list(golden.CASES))
def test_outputs_match_the_saved_reference(tmp_path, name):
    got = golden.manifest(golden.run_case(name, tmp_path))
    outcome, lines = golden.verdict(name, got, golden.references())
    if outcome == "unknown":
        pytest.skip(lines[0])
    assert lines == []
