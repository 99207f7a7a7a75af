"""Teaching in the browser (issue #11): its "Done when" list, driven through Chromium.

The default scenario (``ch2_escape_2d``): the analysis panel against
``reactive-sandbox analyze --json``, a drag changing it, a gain flipping a
condition, refused gain values, the top-down 2-D view, the Space key and the legend
(a broken scenario leaving the dropdown on the scenario shown: tests/browser/test_ui_browser.py).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from sandbox.session.loader import default_path
from sandbox.ui.app import SandboxApp
from sandbox.ui.panel import _OVERLAY_LABELS
from tests.analyses import Analyses
from tests.browser_util import GAP_MS, LOAD_MS, Tab, free_port, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]


def analysed(tab: Tab, timeout: float = 120.0) -> None:
    a = tab.session.analysis
    wait_for(lambda: a.result is not None and not a.busy, timeout=timeout, what="the analysis")
    tab.page.wait_for_timeout(600)  # the panel text reaches the page


def table_rows(tab: Tab) -> list[list[str]]:
    """The stationary-point table as the page shows it: name, kind, position, eig, test."""
    rows = []
    for tr in tab.page.locator("table tr").all():
        cells = [c.inner_text().strip() for c in tr.locator("td").all()]
        if len(cells) == 5 and re.fullmatch(r"▶?[msM]\d+", cells[0]):
            rows.append(cells)
    return rows


def sig4(x: float) -> str:
    return f"{x:.4g}"


def test_analysis_panel_matches_analyze_json(tab: Tab, analyses: Analyses):
    path = default_path()
    assert path is not None
    doc = analyses[path]  # the command, in this process (shared with test_regression)
    analysed(tab)
    rows = table_rows(tab)
    points = doc["stationary_points"]
    assert len(rows) == len(points) > 0
    for row, p in zip(rows, points, strict=True):
        assert row[1] == p["kind"].replace("_", " ")
        assert row[3] == ", ".join(sig4(x) for x in p["eigenvalues"])
        shown = [float(v) for v in row[2].strip("()").split(",")]
        assert np.allclose(shown, p["position"], atol=6e-4)
    body = tab.page.inner_text("body")
    assert f"Pc = {sig4(doc['centripetal_threshold'])}" in body
    for cond in doc["conditions"]:
        assert cond["statement"] in body
    # Every point is drawn with its kind's glyph and name.
    assert len(tab.session.analysis.points) == len(points)


def test_dragging_an_obstacle_changes_the_stationary_points(tab: Tab):
    analysed(tab)
    before = table_rows(tab)
    rev = tab.session.state.world_rev
    world = tab.session.state.setup.world
    shape = world.obstacles[0].shape
    rep = shape.to_shapely().representative_point()
    tab.drag(tab.to_page(np.array([rep.x, rep.y])), (60.0, -30.0))
    wait_for(
        lambda: tab.session.state.world_rev > rev and tab.session.analysis.result is not None,
        what="an edit",
    )
    analysed(tab)
    wait_for(lambda: table_rows(tab) != before, timeout=30, what="the table to change")


def condition_line(tab: Tab, statement: str) -> str:
    text = tab.page.inner_text("body")
    line = next((ln for ln in text.splitlines() if statement in ln), "")
    assert line, f"no condition line with {statement!r}"
    return line


def test_a_gain_change_flips_a_condition_live(tab: Tab):
    # No condition of this scenario turns on k2 within its bounds (Fr stays huge);
    # D does: the sensor-range condition D + R ≤ Rs holds at D = 1.5, R = 0.5, Rs = 2.
    analysed(tab)
    assert condition_line(tab, "D + R ≤ Rs").startswith("✓")
    box = tab.number_box("D")
    box.fill("1.8")
    box.press("Enter")
    wait_for(lambda: tab.session.state.setup.robots[0].controller_params.D == 1.8, what="D")
    analysed(tab)
    wait_for(lambda: condition_line(tab, "D + R ≤ Rs").startswith("✗"), timeout=30, what="the ✗")


def shown(box: object) -> float | None:
    try:
        return float(box.input_value().replace(",", ""))  # type: ignore[attr-defined]
    except ValueError:
        return None


def test_out_of_bounds_gains_are_refused_and_never_clamped(tab: Tab, monkeypatch):
    params = lambda: tab.session.state.setup.robots[0].controller_params  # noqa: E731
    assert params().k1 == 1.0
    box = tab.number_box("k1")
    refused = []
    real = tab.session.state.notify
    monkeypatch.setattr(tab.session.state, "notify", lambda n: (refused.append(n.body), real(n)))
    for k, typed in enumerate(("-5", "500")):
        box.fill(typed)
        box.press("Enter")
        wait_for(lambda k=k: len(refused) > k, what=f"{typed} refused")
        assert "(0, 100]" in refused[k] and "k1" in refused[k]
        tab.page.get_by_text("Gain refused").first.wait_for()
        assert "(0, 100]" in tab.page.inner_text("body")
        tab.page.wait_for_timeout(4 * GAP_MS)
        assert params().k1 == 1.0
        wait_for(lambda: shown(box) == 1.0, what="the box to show the value in force")
        tab.dismiss_notifications()
    # 50 is inside (0, 100]: applied as typed, and still 50 after the box loses focus.
    box.fill("50")
    box.press("Enter")
    wait_for(lambda: params().k1 == 50.0, what="k1 = 50")
    tab.page.get_by_text("Play", exact=True).click()  # blur the box
    tab.page.wait_for_timeout(6 * GAP_MS)
    assert params().k1 == 50.0 and shown(box) == 50.0


def test_a_drag_on_empty_space_keeps_the_view_top_down(tab: Tab):
    cam = tab.session.client.camera
    box = tab.canvas_box()
    # A point of the floor with nothing under it: the top-left of the bounds.
    lo, hi = tab.session.state.setup.world.bounds
    p = np.array([lo[0] + 0.05 * (hi[0] - lo[0]), hi[1] - 0.3 * (hi[1] - lo[1])])
    start = tab.to_page(p)
    assert box["x"] < start[0] < box["x"] + box["width"]
    tab.drag(start, (120.0, 80.0), steps=6)
    tab.page.wait_for_timeout(1500)

    def direction() -> np.ndarray:
        d = np.asarray(cam.position) - np.asarray(cam.look_at)
        return d / np.linalg.norm(d)

    wait_for(lambda: direction()[2] > 0.9999, what="the view back to top-down")
    assert all(np.allclose(o.shape.reference, o0.shape.reference) for o, o0 in zip(
        tab.session.state.setup.world.obstacles, tab.session.state.loaded.setup.world.obstacles,
        strict=True,
    ))  # fmt: skip


def test_space_toggles_play_and_s_steps(tab: Tab):
    tab.page.get_by_text("paused").first.click()  # focus off any input
    tab.page.wait_for_timeout(GAP_MS)
    tab.page.keyboard.press("Space")
    wait_for(lambda: tab.session.state.playing, what="Space to play")
    tab.page.wait_for_timeout(3 * GAP_MS)
    tab.page.keyboard.press("Space")
    wait_for(lambda: not tab.session.state.playing, what="Space to pause")
    steps = tab.session.state.sim.steps
    tab.page.keyboard.press("s")
    wait_for(lambda: tab.session.state.sim.steps == steps + 1, what="S to step")
    tab.page.keyboard.press("r")
    wait_for(lambda: tab.session.state.sim.t == 0.0, what="R to reset")


def test_the_legend_names_every_overlay(tab: Tab):
    body = tab.page.inner_text("body")
    for label in _OVERLAY_LABELS.values():
        assert label in body  # the toggles
    for meaning in (
        "level curves of P",
        "level curves of Pr",
        "level curves of Pa",
        "repelling region",
        "local minimum",
        "saddle",
        "maximum",
        "region of attraction M",
        "planned goal",
        "trail",
        "sensor range",
        "basin map",
    ):
        assert meaning in body, meaning


def test_a_page_whose_server_went_away_says_so(browser):
    from sandbox.ui.watchdog import SILENCE_S

    a = SandboxApp(None, port=free_port()).start()
    t = Tab(browser, a)
    try:
        # The watchdog runs from an image's onerror: wait until it is armed.
        t.page.wait_for_function("() => window.__rcsWatch === 1", timeout=LOAD_MS)
        t.page.locator("[data-rcs-beat]").first.wait_for(state="attached", timeout=LOAD_MS)
        assert t.page.locator("#rcs-gone").count() == 0
        a.stop()
        # SILENCE_S after the last beat; the margin is for a busy machine's timers.
        t.page.locator("#rcs-gone").wait_for(timeout=int((SILENCE_S + 60) * 1000))
        assert "Disconnected" in t.page.inner_text("#rcs-gone")
    finally:
        t.close()
