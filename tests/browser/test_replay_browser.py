"""The exported replay in headless Chromium, from a file:// URL with no server, and
the panel's "Download replay (HTML)" button."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sandbox.cli.main import main
from sandbox.session import commands as c
from tests.browser_util import LOAD_MS, Tab, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
EMBED = 'window.__VISER_EMBED_DATA__="'
_RECTS = """Array.from(document.querySelectorAll('canvas')).map(c => {
  const r = c.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; })"""


def _scene_pixels(page: Any) -> np.ndarray:
    """The largest canvas, without its outer quarter (notifications, timeline)."""
    from PIL import Image

    rects = page.evaluate(_RECTS)
    x, y, w, h = max(rects, key=lambda r: r[2] * r[3])
    box = {"x": x, "y": y, "width": w, "height": h}
    clip = {
        "x": box["x"] + box["width"] * 0.25,
        "y": box["y"] + box["height"] * 0.2,
        "width": box["width"] * 0.5,
        "height": box["height"] * 0.6,
    }
    png = page.screenshot(clip=clip, timeout=LOAD_MS)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def test_exported_replay_plays_offline_from_a_file(browser: Any, tmp_path: Path) -> None:
    out = tmp_path / "ch2_escape_2d.html"
    scenario = str(SCENARIOS / "ch2_escape_2d.json")
    assert main(["export", scenario, "--html", str(out), "--duration", "12"]) == 0
    # No server is left: the replay's recording server is gone and the page has no
    # websocket to talk to.
    context = browser.new_context(viewport={"width": 900, "height": 600})
    try:
        page = context.new_page()
        urls: list[str] = []
        sockets: list[str] = []
        page.on("request", lambda r: urls.append(r.url))
        page.on("websocket", lambda ws: sockets.append(ws.url))
        page.goto(out.as_uri())
        page.wait_for_function("document.querySelectorAll('canvas').length > 0", timeout=LOAD_MS)
        page.wait_for_timeout(3000)  # the first frames
        first = _scene_pixels(page)
        page.wait_for_timeout(2500)
        second = _scene_pixels(page)
        changed = np.any(np.abs(first - second) > 40, axis=2)
        assert changed.sum() > 50, "the robots did not move between the screenshots"
        # Something was drawn (not a blank canvas): obstacles are dark.
        assert (second.sum(axis=2) < 300).sum() > 100
        fetched = [u for u in urls if not u.startswith(("data:", "blob:"))]
        assert fetched == [out.as_uri()], fetched
        assert sockets == []
    finally:
        context.close()


def test_download_replay_button_sends_the_run_so_far(tab: Tab) -> None:
    tab.load(SCENARIOS / "round_obstacle.json")  # the session's page, as opened on it
    st = tab.session.state
    tab.session.put(c.Step(count=100))
    wait_for(lambda: st.sim is not None and st.sim.t >= 0.99, what="the steps")
    with tab.page.expect_download(timeout=LOAD_MS) as info:
        tab.click("Download replay (HTML)")
    download = info.value
    assert download.suggested_filename == "round-obstacle-replay-1s.html"
    text = Path(download.path()).read_text()
    assert EMBED in text and len(text) > 500_000
    tab.page.get_by_text("Replay ready").wait_for(timeout=LOAD_MS)
