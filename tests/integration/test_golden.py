"""The golden runs (tests/golden/golden.py) give the outputs of the saved reference."""

import pytest

from tests.golden import golden


@pytest.mark.slow
@pytest.mark.parametrize("name", list(golden.CASES))
def test_outputs_match_the_saved_reference(tmp_path, name):
    got = golden.manifest(golden.run_case(name, tmp_path))
    assert golden.compare_any(name, got, golden.references()) == []
