"""Shared helpers: the repository root, an in-process CLI runner, a radio override."""

from pathlib import Path

import pytest

from desim.cli import main

ROOT = Path(__file__).resolve().parents[1]
DROP_ALL_SUPERFRAMES = "radio.sch.pathloss={type='unit_disk', range_m=0.5}"
"""A --set override under which the service channel delivers no superframe (a 0.5 m unit disk)."""


@pytest.fixture
def cli(capfd):
    """Run `desim ARGS...` in-process; returns (exit status, stdout, stderr)."""

    def run(*args: str) -> tuple[int, str, str]:
        status = main([str(a) for a in args])
        out, err = capfd.readouterr()
        return status, out, err

    return run
