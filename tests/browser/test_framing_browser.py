"""Chapter 6 in the browser at first load: every agent is drawn at least 8 px wide on a
1400 × 900 page (issue "Ready for a class": its 17-km scenes opened framed on the
bounds, the 2-m agents a fraction of a pixel).

Measured twice for each agent: from the camera (pixels per metre at the look-at
distance times the body's diameter) and from a screenshot (the runs of pixels
unlike the floor through the agent's projected position).  ``SCREENSHOT_DIR`` set: the canvas is saved there.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sandbox.ui.app import SandboxApp
from tests import browser_util
from tests.browser_util import Tab, free_port, require_browser, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]

ROOT = Path(__file__).resolve().parents[2]
CH6 = sorted((ROOT / "scenarios").glob("ch6_*.json"))
PAGE = {"width": 1400, "height": 900}
MIN_PX = 8.0


@pytest.fixture(scope="module")
def ch6_app() -> Iterator[SandboxApp]:
    require_browser()
    app = SandboxApp(CH6[0], port=free_port()).start()
    yield app
    app.stop()


@pytest.fixture(scope="module")
def page(browser: Any, ch6_app: SandboxApp) -> Iterator[Tab]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(browser_util, "VIEWPORT", PAGE)
        t = Tab(browser, ch6_app)
    yield t
    t.close()


def _framed(tab: Tab) -> bool:
    """The camera is where the tab framed it, for the canvas size it has now."""
    s = tab.session
    cam = s.client.camera  # type: ignore[union-attr]
    pose = getattr(s, "_framed_pose", None)
    if pose is None or cam.update_timestamp == 0.0:
        return False
    now = np.concatenate([cam.position, cam.look_at])
    box = tab.canvas_box()
    same_size = (
        abs(box["width"] - cam.image_width) <= 2 and abs(box["height"] - cam.image_height) <= 2
    )
    return bool(same_size and np.allclose(now, pose, rtol=1e-4, atol=1e-6))


def pixels_per_metre(tab: Tab) -> float:
    cam = tab.session.client.camera  # type: ignore[union-attr]
    dist = float(np.linalg.norm(cam.position - cam.look_at))
    return tab.canvas_box()["height"] / (2.0 * dist * np.tan(cam.fov / 2.0))


def marker_size(img: np.ndarray, at: tuple[float, float], expected: float) -> tuple[int, int]:
    """Width and height (px) of what is drawn at ``at`` over the floor around it: the
    runs of pixels unlike the floor along the row and the column through ``at``.

    The floor's colour is the median of a ring about ``at`` well outside the marker.
    Runs, not a blob: the label beside a marker touches it at a corner, and a line
    across it (a target gizmo's axis) lengthens one run but not the other.
    """
    reach = max(6, round(expected))
    x0, y0 = round(at[0]), round(at[1])
    ys, xs = np.mgrid[-3 * reach : 3 * reach + 1, -3 * reach : 3 * reach + 1]
    d = np.hypot(xs, ys)
    ring = (d > 2.2 * reach) & (d < 3.0 * reach)
    yy, xx = ys[ring] + y0, xs[ring] + x0
    inside = (yy >= 0) & (yy < img.shape[0]) & (xx >= 0) & (xx < img.shape[1])
    floor = np.median(img[yy[inside], xx[inside]], axis=0)
    unlike = np.abs(img - floor).max(axis=-1) > 40
    return _run(unlike[y0, :], x0, 2 * reach), _run(unlike[:, x0], y0, 2 * reach)


def _run(line: np.ndarray, at: int, cap: int) -> int:
    """Length of the run of ``line`` through index ``at`` (0 if ``line[at]`` is off),
    at most ``cap`` each way."""
    if not line[at]:
        return 0
    lo = hi = at
    while lo > 0 and at - lo < cap and line[lo - 1]:
        lo -= 1
    while hi < len(line) - 1 and hi - at < cap and line[hi + 1]:
        hi += 1
    return hi - lo + 1


@pytest.mark.parametrize("path", CH6, ids=lambda p: p.stem)
def test_every_agent_is_at_least_8_px_at_first_load(page: Tab, path: Path) -> None:
    st = page.session.state
    if st.loaded is None or st.loaded.path is None or st.loaded.path.resolve() != path.resolve():
        page.load(path)
    wait_for(lambda: _framed(page), timeout=60, what="the camera framed for the canvas")
    box = page.canvas_box()
    assert box["width"] > 700 and box["height"] > 600, box
    ppm = pixels_per_metre(page)
    setup = st.setup
    assert setup is not None and st.sim is not None and st.sim.t == 0.0
    img = page.canvas_pixels()
    folder = os.environ.get("SCREENSHOT_DIR")
    if folder:
        page.page.screenshot(path=str(Path(folder) / f"framing_{path.stem}.png"))
    positions = st.sim.positions()
    for i, robot in enumerate(setup.robots):
        radius = float(robot.model_params.radius)
        expected = 2.0 * radius * ppm
        assert expected >= MIN_PX, (robot.id, expected)
        x, y = page.to_page(positions[i])
        at = (x - box["x"], y - box["y"])
        assert 0 <= at[0] < img.shape[1] and 0 <= at[1] < img.shape[0], (robot.id, at)
        w, h = marker_size(img, at, expected)
        # the drawn marker: the body, plus its start ring's 1.5-px outline
        assert MIN_PX <= min(w, h) <= expected + 4, (robot.id, w, h, expected)
