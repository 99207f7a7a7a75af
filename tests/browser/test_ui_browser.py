"""``reactive-sandbox serve`` driven by headless Chromium through Playwright.

The server runs in-process on a free port, so each test can look at the Python
session behind its tab.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sandbox.core.controllers import CONTROLLERS
from sandbox.session import commands as c
from sandbox.ui.app import SandboxApp
from tests.browser_util import GAP_MS, Tab, free_port, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]

ROOT = Path(__file__).resolve().parents[2]


def curves_signature(tab: Tab) -> tuple[int, float]:
    field = tab.session.field
    assert field is not None and field.grid is not None
    from sandbox.report.field_grid import level_curves

    curves = level_curves(field.grid, "composite")
    return curves.count, float(np.round(curves.segments.sum(), 6))


def test_page_renders_a_scene(tab: Tab):
    px = tab.canvas_pixels()
    assert px.shape[0] > 300 and px.shape[1] > 300
    assert px.reshape(-1, 3).std(axis=0).max() > 10, "the WebGL canvas is blank"
    colors = np.unique(px.reshape(-1, 3)[::7], axis=0)
    assert len(colors) > 50
    # Obstacles (dark slate) and the floor (near white) are both on screen.
    lum = px.mean(axis=2)
    assert (lum < 150).mean() > 0.005 and (lum > 230).mean() > 0.2
    page_text = tab.page.inner_text("body")
    assert "Share" not in page_text  # viser's share button is hidden
    assert tab.session.state.error is None


def test_controller_dropdown_lists_every_controller_the_robots_can_run(tab: Tab):
    from sandbox.ui.panel import controller_options

    offered = tab.options("Controller")
    assert offered == controller_options(tab.session.state.setup)
    # The default scenario's robots are double integrators: polar (twist) is left out,
    # every other registered controller is offered.
    assert offered == [k for k in CONTROLLERS if k != "polar"]


def test_choosing_a_controller_reaches_the_session(tab: Tab):
    current = tab.session.state.controller_kind()
    other = next(k for k in CONTROLLERS if k != current)
    tab.choose("Controller", other)
    wait_for(lambda: tab.session.state.controller_kind() == other, what="controller change")
    assert all(r.controller.kind == other for r in tab.session.state.setup.robots)
    # The gain controls now belong to the new controller.
    tab.page.get_by_text(f"Gains ({other})").wait_for()  # the context default: a busy machine


def test_unfit_controller_is_left_out_with_its_reason_and_refused(browser, monkeypatch):
    fake = replace(CONTROLLERS["pfm"], kind="only3d", title="Only 3-D", dims=frozenset({3}))
    monkeypatch.setitem(CONTROLLERS, "only3d", fake)  # type: ignore[arg-type]
    a = SandboxApp(None, port=free_port()).start()
    try:
        t = Tab(browser, a)
        assert "only3d" not in t.options("Controller")
        t.page.get_by_text("only3d", exact=False).first.wait_for()  # the reason, below it
        assert "3-D only" in t.page.inner_text("body")
        # Sent anyway (as a stale page might), it is refused and nothing changes.
        before = t.session.state.controller_kind()
        t.session.put(c.SetController("only3d"))
        t.page.get_by_text("Cannot use Only 3-D").wait_for()  # the context default: a busy machine
        assert t.session.state.controller_kind() == before
        t.close()
    finally:
        a.stop()


def test_play_moves_the_robot(tab: Tab):
    p0 = tab.session.state.sim.positions().copy()
    tab.click("Play")
    wait_for(lambda: tab.session.state.sim.t > 0.5, what="simulated time")
    assert tab.session.state.playing
    moved = np.linalg.norm(tab.session.state.sim.positions() - p0, axis=1)
    assert moved.max() > 0.05
    # The robot's node in this tab's scene follows the simulation.
    node = tab.session.view.robots[0].position[:2]
    wait_for(
        lambda: np.linalg.norm(tab.session.view.robots[0].position[:2] - p0[0][:2]) > 0.05,
        what="robot node to move",
    )
    del node
    tab.click("Pause")
    wait_for(lambda: not tab.session.state.playing, what="pause")
    t = tab.session.state.sim.t
    tab.page.wait_for_timeout(300)
    assert tab.session.state.sim.t == t
    tab.click("Step")
    wait_for(lambda: tab.session.state.sim.t > t, what="one step")
    tab.click("Reset")
    wait_for(lambda: tab.session.state.sim.t == 0.0, what="reset")


def test_dragging_the_goal_through_the_queue_updates_the_level_curves(tab: Tab):
    state = tab.session.state
    goal_id = state.setup.robots[0].target
    sig0 = curves_signature(tab)
    shot0 = tab.canvas_pixels()
    old = np.asarray(state.setup.world.targets[goal_id].position, dtype=float)
    new = old + np.array([-3.0, -2.0])
    tab.session.put(c.MoveTarget(goal_id, tuple(new)))
    wait_for(
        lambda: np.allclose(tab.session.state.setup.world.targets[goal_id].position, new),
        what="goal moved in the session",
    )
    wait_for(lambda: curves_signature(tab) != sig0, what="level curves to change")
    assert tuple(tab.session.field.grid.field.goal) == tuple(new)
    tab.page.wait_for_timeout(600)
    diff = np.abs(tab.canvas_pixels() - shot0).sum(axis=2)
    assert (diff > 60).mean() > 0.01, "the drawn curves did not change"


def test_dragging_with_the_real_mouse(tab: Tab):
    state = tab.session.state
    world = state.setup.world
    assert world.obstacles, "the default scenario has obstacles"
    # An obstacle: grab a point inside it and drag.
    shape = world.obstacles[0].shape
    ref0 = np.asarray(shape.reference, dtype=float)
    rep = shape.to_shapely().representative_point()
    inside = np.array([rep.x, rep.y])
    start = tab.to_page(inside)
    sig0 = curves_signature(tab)
    tab.drag(start, (80.0, -40.0))
    wait_for(
        lambda: (
            np.linalg.norm(tab.session.state.setup.world.obstacles[0].shape.reference - ref0) > 0.2
        ),
        what="obstacle moved by the mouse",
    )
    moved = tab.session.state.setup.world.obstacles[0].shape.reference - ref0
    assert moved[0] > 0 and moved[1] > 0  # screen right/up = world +x/+y
    wait_for(lambda: curves_signature(tab) != sig0, what="curves after the obstacle drag")
    # The goal: grab its marker.
    goal_id = state.setup.robots[0].target
    g0 = np.asarray(tab.session.state.setup.world.targets[goal_id].position, dtype=float)
    tab.drag(tab.to_page(g0), (-60.0, 30.0))
    wait_for(
        lambda: np.linalg.norm(tab.session.state.setup.world.targets[goal_id].position - g0) > 0.2,
        what="goal moved by the mouse",
    )
    gm = tab.session.state.setup.world.targets[goal_id].position - g0
    assert gm[0] < 0 and gm[1] < 0  # screen left/down = world −x/−y
    assert tab.session.latencies  # each drag frame was timed (figures: benchmarks.browser)


def test_two_tabs_do_not_share_state_and_closing_one_ends_its_session(
    tab: Tab,
    browser,
    app,
):
    b = tab  # the module's page, as it opened
    a = Tab(browser, app)
    closed = False
    try:
        assert a.session is not b.session
        assert a.session.state is not b.session.state
        assert a.session.client.client_id != b.session.client.client_id
        other = next(k for k in CONTROLLERS if k != a.session.state.controller_kind())
        kind_b = b.session.state.controller_kind()
        rev_a, rev_b = a.session.state.world_rev, b.session.state.world_rev
        a.choose("Controller", other)
        a.click("Play")
        wait_for(lambda: a.session.state.sim.t > 0.3, what="tab A running")
        goal_id = a.session.state.setup.robots[0].target
        g = np.asarray(a.session.state.setup.world.targets[goal_id].position) + 1.0
        a.session.put(c.MoveTarget(goal_id, tuple(g)))
        wait_for(lambda: a.session.state.world_rev > rev_a, what="edit")
        b.page.wait_for_timeout(400)
        assert b.session.state.world_rev == rev_b
        assert b.session.state.sim.t == 0.0 and not b.session.state.playing
        assert b.session.state.controller_kind() == kind_b
        assert not np.allclose(b.session.state.setup.world.targets[goal_id].position, g)
        assert b.page.get_by_label("Controller", exact=True).input_value() == kind_b
        assert "paused" in b.page.inner_text("body")
        # Closing tab A (playing) ends its session; B's goes on.
        session = a.session
        assert session.state.playing
        a.close()
        closed = True
        wait_for(lambda: not session.alive, what="the session thread to end")
        assert session not in app.session_list()
        assert b.session.alive and b.session in app.session_list()
    finally:
        if not closed:
            a.close()


def test_bad_scenario_file_shows_an_error_and_the_dropdown_stays_on_the_scenario_shown(
    browser,
    tmp_path,
    monkeypatch,
):
    good = ROOT / "scenarios" / "round_obstacle.json"
    shutil.copy(good, tmp_path / "good.json")
    (tmp_path / "broken.json").write_text(
        json.dumps({"version": 1, "name": "broken", "dimension": 2, "nonsense": True})
    )
    (tmp_path / "not_json.json").write_text("{ this is not json")
    monkeypatch.setenv("REACTIVE_SANDBOX_SCENARIOS", str(tmp_path))
    a = SandboxApp(str(tmp_path / "good.json"), port=free_port()).start()
    try:
        t = Tab(browser, a)
        good_label = "Other · One round obstacle: only a saddle, no trap (Remark 2.2.1)"
        assert t.options("Scenario") == ["broken.json", good_label, "not_json.json"]
        t.choose("Scenario", "broken.json")
        t.page.get_by_text("Cannot load").first.wait_for()  # the context default: a busy machine
        body = t.page.inner_text("body")
        assert "broken.json" in body
        wait_for(
            lambda: t.page.get_by_label("Scenario", exact=True).input_value() == good_label,
            what="the dropdown back on the scenario shown",
        )
        assert t.session.state.loaded.path.name == "good.json"  # still running
        t.choose("Scenario", "not_json.json")
        wait_for(lambda: "not_json.json" in (t.session.state.error or ""), what="second error")
        # The page still works: play the scenario that is loaded.
        t.click("Play")
        wait_for(lambda: t.session.state.sim.t > 0.2, what="playing after errors")
        assert t.canvas_pixels().reshape(-1, 3).std(axis=0).max() > 10
        assert not t.session.errors
        t.close()
    finally:
        a.stop()


def test_gain_controls_reach_the_session(tab: Tab):
    state = tab.session.state
    kind = state.controller_kind()
    params = state.setup.robots[0].controller_params
    assert tab.page.get_by_text(f"Gains ({kind})").is_visible()
    for name in type(params).model_fields:
        assert tab.page.locator("label", has_text=name).count() > 0, name
    box = tab.number_box("k2")
    box.fill("250")
    box.press("Enter")
    wait_for(
        lambda: tab.session.state.setup.robots[0].controller_params.k2 == 250.0,
        what="gain typed in the box",
    )
    assert tab.session.state.controller_kind() == kind
    wait_for(lambda: tab.session.field.grid.field.k2 == 250.0, what="field with new k2")
    # The (logarithmic) slider: keyboard steps on its thumb.
    thumb = tab.slider_thumb("log₁₀ k1")
    thumb.focus()
    for _ in range(3):
        thumb.press("ArrowRight")
        tab.page.wait_for_timeout(GAP_MS)
    wait_for(
        lambda: tab.session.state.setup.robots[0].controller_params.k1 > 1.0,
        what="slider step",
    )


def test_dragging_a_robot_start_while_paused(tab: Tab):
    state = tab.session.state
    p0 = state.sim.positions()[0].copy()
    tab.drag(tab.to_page(p0), (50.0, -50.0))
    wait_for(
        lambda: np.linalg.norm(tab.session.state.setup.robots[0].x0[:2] - p0[:2]) > 0.2,
        what="start moved by the mouse",
    )
    s = tab.session.state
    assert s.sim.t == 0.0
    assert np.allclose(s.sim.positions()[0], s.setup.robots[0].x0[:2])
    moved = s.setup.robots[0].x0[:2] - p0[:2]
    assert moved[0] > 0 and moved[1] > 0
