"""desim view in a real browser: a run's replay page loads in headless Chromium without console errors,
and moving the time slider changes what is drawn. The screenshot is kept as a test artifact."""

import io
import json
import os
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from PIL import Image, ImageChops

from analysis.replay import write_view
from desim.config import load_scenario
from desim.experiment.run import run_one
from tests.browser.cdp import Chromium, browser_path

ARTIFACTS = Path(
    os.environ.get("DESIM_TEST_ARTIFACTS", Path(__file__).resolve().parents[2] / "runs" / "test-artifacts")
)
MAX_VIEW_BYTES = 20_000_000


@pytest.fixture(scope="module")
def view_page(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("view") / "run"
    config, _ = load_scenario(
        "lane_change/setting1",
        ["simulation.duration_s=60", "output.positions_hz=10", "demand.depart_window_s=30"],
    )
    run_one(config, folder)
    return write_view(folder)


def _moved(browser: Chromium, t_s: float) -> None:
    browser.evaluate(
        f"(() => {{ const s = document.getElementById('time'); s.value = {t_s}; "
        "s.dispatchEvent(new Event('input')); })()"
    )


@pytest.mark.skipif(browser_path() is None, reason="no chromium (make test installs Debian's chromium)")
def test_the_replay_renders_and_the_slider_changes_the_drawing(view_page):
    assert view_page.stat().st_size < MAX_VIEW_BYTES
    with Chromium() as browser:
        browser.open(view_page)
        _moved(browser, 20.0)
        browser.evaluate("document.getElementById('fitv').click()")  # vehicles big enough to move pixels
        first = browser.screenshot()
        _moved(browser, 45.0)
        second = browser.screenshot()
        assert browser.evaluate("document.getElementById('clock').textContent") == "45.0 s"
        errors = list(browser.errors)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    (ARTIFACTS / "view.png").write_bytes(second)
    assert errors == []
    a, b = (Image.open(io.BytesIO(png)).convert("RGB") for png in (first, second))
    changed = ImageChops.difference(a, b).convert("L").point(lambda v: 255 if v else 0).histogram()[255]
    assert changed > 500, f"only {changed} pixels changed between t = 20 s and t = 45 s"


@pytest.mark.skipif(browser_path() is None, reason="no chromium (make test installs Debian's chromium)")
def test_ghosts_are_drawn_at_their_instants(view_page):
    ghosts = pq.read_table(view_page.parent / "ghosts.parquet").to_pandas()
    summary = json.loads((view_page.parent / "summary.json").read_text())
    assert len(ghosts) == summary["ghosts"] > 0  # one row per ghost the summary counts
    t_s = round(float(ghosts.t_s.iloc[0]), 1)
    with Chromium() as browser:
        browser.open(view_page)
        _moved(browser, t_s)
        now = browser.evaluate("document.getElementById('now').textContent")
        assert f"ghost of {ghosts.av.iloc[0]}" in now
        assert browser.evaluate("D.ghosts.length") == len(ghosts)
        assert list(browser.errors) == []
