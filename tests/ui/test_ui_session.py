"""The session command queue and state, headless (no viser client, no browser)."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import viser

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.geometry import Circle, Rectangle
from sandbox.session import commands as c
from sandbox.session.live_edits import controller_choices, move_obstacle, rebuild
from sandbox.session.loader import LoadError, ScenarioChoice, catalog, from_setup, load
from sandbox.session.recordings import Decimating, Trail
from sandbox.session.state import SessionState
from sandbox.ui.panel import Panel, controller_options
from sandbox.ui.plots import status_text
from sandbox.ui.scene import SceneView, gizmo_drag_command, node_drag_command
from sandbox.ui.tab import Session
from tests.browser_util import free_port, wait_for
from tests.engine_util import point_mass_setup

ROOT = Path(__file__).resolve().parents[2]


def make_state(**kw) -> SessionState:
    setup = point_mass_setup(
        [(2.0, 3.0), (2.0, 12.0)],
        (18.0, 13.5),
        [Circle((10.0, 8.5), 2.5), Rectangle((14.0, 4.0), (2.0, 1.0))],
        duration=60.0,
        **kw,
    )
    return SessionState([], from_setup(setup, title="test"))


# -- the queue ------------------------------------------------------------------


def test_queue_is_fifo_and_coalesces_runs_of_the_same_drag():
    q = c.CommandQueue()
    q.put(c.Play())
    for k in range(5):
        q.put(c.MoveObstacle(0, (k, 0.0)))
    q.put(c.MoveObstacle(1, (9.0, 9.0)))
    q.put(c.MoveObstacle(0, (7.0, 7.0)))
    q.put(c.SetGain("k1", 2.0))
    q.put(c.SetGain("k1", 3.0))
    q.put(c.Pause())
    out = q.drain()
    assert [type(x).__name__ for x in out] == [
        "Play", "MoveObstacle", "MoveObstacle", "MoveObstacle", "SetGain", "Pause",
    ]  # fmt: skip
    assert out[1].position == (4, 0.0) and out[2].index == 1 and out[3].position == (7.0, 7.0)
    assert out[4].value == 3.0
    assert q.drain() == [] and len(q) == 0


def test_queue_coalesces_drag_phases_of_one_object_but_keeps_begin_and_end():
    q = c.CommandQueue()
    q.put(c.BeginDrag("obstacle", 0, (1.0, 1.0, 0.0)))
    for k in range(4):
        q.put(c.Drag("obstacle", 0, (k, 1.0, 0.0)))
    q.put(c.Drag("robot", 0, (5.0, 5.0, 0.0)))
    q.put(c.Drag("obstacle", 0, (6.0, 1.0, 0.0)))
    q.put(c.EndDrag("obstacle", 0, (7.0, 1.0, 0.0)))
    q.put(c.BeginDrag("obstacle", 0, (7.0, 1.0, 0.0)))
    out = q.drain()
    assert [type(x).__name__ for x in out] == ["BeginDrag", "Drag", "Drag", "EndDrag", "BeginDrag"]
    assert out[1].pointer == (3, 1.0, 0.0) and out[2].kind == "robot"
    assert out[3].pointer == (7.0, 1.0, 0.0)


def test_queue_wait_wakes_on_put_from_another_thread():
    q = c.CommandQueue()
    threading.Timer(0.05, lambda: q.put(c.Step())).start()
    assert q.wait(2.0)  # woken by the put, not timed out
    assert isinstance(q.drain()[0], c.Step)
    assert not q.wait(0.01)


def test_commands_are_immutable_and_timestamped():
    cmd = c.MoveTarget("goal", (1.0, 2.0))
    with pytest.raises(AttributeError):
        cmd.position = (0, 0)  # type: ignore[misc]
    assert 0 < cmd.issued <= time.perf_counter()


# -- the state --------------------------------------------------------------------


def test_play_advance_moves_the_robots_and_pause_stops():
    s = make_state()
    p0 = s.sim.positions().copy()
    s.apply(c.Play())
    for _ in range(20):  # a budget no step exceeds, even loading compiled kernels
        s.advance(1 / 30, budget=60.0)
    assert s.sim.t == pytest.approx(20 / 30, abs=0.02)
    assert np.linalg.norm(s.sim.positions() - p0, axis=1).min() > 0.05
    s.apply(c.Pause())
    t = s.sim.t
    assert s.advance(0.5, budget=1.0) == 0 and s.sim.t == t


def test_speed_multiplier_and_wall_budget():
    s = make_state()
    s.apply(c.SetSpeed(10.0))
    s.apply(c.Play())
    s.advance(0.1, budget=10.0)
    assert s.sim.t == pytest.approx(1.0, abs=0.02)
    s.apply(c.SetSpeed(1000.0))
    assert s.speed == 100.0
    steps = s.advance(0.2, budget=0.0)  # no wall time: one step, the rest is dropped
    assert steps == 1


def test_step_and_reset():
    s = make_state()
    s.apply(c.Step(count=5))
    assert s.sim.steps == 5 and not s.playing
    rev = s.reset_rev
    s.apply(c.Reset())
    assert s.sim.t == 0 and s.reset_rev == rev + 1 and len(s.plots[0]) == 1


def test_dragging_an_obstacle_keeps_the_robot_state():
    s = make_state()
    s.apply(c.Play())
    for _ in range(10):
        s.advance(1 / 30, budget=1.0)
    x_before, t_before = s.sim.positions().copy(), s.sim.t
    rev = s.world_rev
    s.apply(c.MoveObstacle(0, (11.0, 9.0)))
    assert s.world_rev == rev + 1
    assert np.allclose(s.setup.world.obstacles[0].shape.reference, [11.0, 9.0])
    assert np.array_equal(s.sim.positions(), x_before) and s.sim.t == t_before
    assert s.loaded.setup.world.obstacles[0].shape.reference[0] == 10.0  # original kept
    s.advance(1 / 30, budget=1.0)
    assert s.sim.t > t_before


def test_dragging_the_goal_changes_where_robots_go():
    s = make_state()
    s.apply(c.MoveTarget("goal", (3.0, 14.0)))
    assert np.allclose(s.setup.world.targets["goal"].position, [3.0, 14.0])
    s.apply(c.Play())
    for _ in range(60):
        s.advance(1 / 30, budget=1.0)
    d = np.linalg.norm(s.sim.positions()[1] - [3.0, 14.0])
    assert d < np.linalg.norm(np.array([2.0, 12.0]) - [3.0, 14.0])


def test_positions_are_clamped_to_bounds():
    s = make_state()
    s.apply(c.MoveTarget("goal", (-50.0, 99.0)))
    assert np.allclose(s.setup.world.targets["goal"].position, [0.0, 20.0])
    s.apply(c.MoveTarget("goal", (float("nan"), 1.0)))
    assert s.notices and "bad position" in s.notices[-1].body


def test_robot_start_moves_only_while_paused():
    s = make_state()
    s.apply(c.MoveRobotStart(0, (1.0, 1.0)))
    assert np.allclose(s.sim.positions()[0], [1.0, 1.0]) and s.sim.t == 0
    s.apply(c.Play())
    s.apply(c.MoveRobotStart(0, (5.0, 1.0)))
    assert s.notices[-1].title == "Pause first"
    assert np.allclose(s.setup.robots[0].x0[:2], [1.0, 1.0])


def test_gain_change_applies_to_peers_and_is_validated():
    s = make_state()
    s.apply(c.Play())
    s.advance(0.1, budget=1.0)
    t = s.sim.t
    s.apply(c.SetGain("k2", 250.0))
    assert all(r.controller_params.k2 == 250.0 for r in s.setup.robots)
    assert s.sim.t == t  # continues
    s.apply(c.SetGain("k2", -1.0))
    assert s.notices and s.setup.robots[0].controller_params.k2 == 250.0
    s.apply(c.SetGain("nope", 1.0))
    assert "no gain" in s.notices[-1].body
    s.apply(c.ResetGains())
    assert s.setup.robots[0].controller_params.k2 == 100.0


def test_controller_switch_and_refusal(monkeypatch):
    s = make_state()
    other = next(k for k in CONTROLLERS if k != "pfm")
    s.apply(c.SetController(other))
    assert s.controller_kind() == other
    assert all(r.controller.kind == other for r in s.setup.robots)
    from dataclasses import replace

    fake = replace(CONTROLLERS["pfm"], kind="only3d", dims=frozenset({3}))
    monkeypatch.setitem(CONTROLLERS, "only3d", fake)  # type: ignore[arg-type]
    rev = s.controller_rev
    s.apply(c.SetController("only3d"))
    assert s.controller_kind() == other
    assert "3-D only" in s.notices[-1].body and s.controller_rev == rev + 1
    s.apply(c.SetController("does-not-exist"))
    assert s.controller_kind() == other


def test_collision_and_goal_events_are_logged():
    setup = point_mass_setup([(2.0, 2.0)], (3.0, 2.0), [], duration=30.0)
    s = SessionState([], from_setup(setup))
    s.apply(c.SetSpeed(20.0))
    s.apply(c.Play())
    for _ in range(40):
        s.advance(0.1, budget=1.0)
    assert any("reached its goal" in e for e in s.events)
    assert np.isfinite(s.sim.time_to_goal[0])


def test_overlay_toggle_and_robot_selection():
    s = make_state()
    s.apply(c.SetOverlay("attractive", True))
    assert s.overlays["attractive"]
    s.apply(c.SelectRobot(1))
    assert s.robot == 1
    s.apply(c.SelectRobot(5))
    assert s.robot == 1 and s.notices


def test_loading_files_and_bad_files(tmp_path: Path):
    good = ROOT / "scenarios" / "round_obstacle.json"
    bad = tmp_path / "broken.json"
    bad.write_text(json.dumps({"version": 2}))
    choices = [ScenarioChoice("good", good), ScenarioChoice("bad", bad)]
    s = SessionState(choices, good)
    assert s.error is None and s.scenario_label == "good"
    s.apply(c.LoadScenario("bad"))
    assert s.error and "broken.json" in s.error and s.notices
    assert s.loaded.path == good  # the previous scenario keeps running
    with pytest.raises(LoadError):
        load(bad)
    s2 = SessionState(choices, bad)
    assert s2.setup is None and s2.error
    s2.apply(c.Play())  # harmless without a scenario
    s2.apply(c.LoadScenario("good"))
    assert s2.setup is not None and s2.error is None


def test_catalog_lists_the_scenario_dir(tmp_path: Path, monkeypatch):
    (tmp_path / "a.json").write_text("{}")
    (tmp_path / "b.json").write_text("{}")
    monkeypatch.setenv("REACTIVE_SANDBOX_SCENARIOS", str(tmp_path))
    extra = ROOT / "scenarios" / "round_obstacle.json"
    labels = [ch.label for ch in catalog(extra)]
    title = "Other · One round obstacle: only a saddle, no trap (Remark 2.2.1)"
    assert labels == [title, "a.json", "b.json"]  # unreadable titles: the file name
    assert [ch.label for ch in catalog(tmp_path / "a.json")] == ["a.json", "b.json"]


def test_rebuild_keeps_state_and_reinitialises_memory():
    s = make_state()
    s.apply(c.Step(count=30))
    world = move_obstacle(s.setup.world, 1, np.array([15.0, 5.0]), s.sim.t)
    from dataclasses import replace

    new = rebuild(s.sim, replace(s.setup, world=world), keep_memory=False)
    assert new.t == s.sim.t and new.steps == 30
    assert np.array_equal(new.positions(), s.sim.positions())
    assert np.array_equal(new.min_clearance, s.sim.min_clearance)


def test_history_buffers():
    d = Decimating(2, capacity=8)
    for k in range(100):
        d.append(np.array([k, 2 * k]))
    cols = d.columns()
    assert cols.shape[0] == 2 and 4 <= cols.shape[1] <= 9
    assert cols[0, 0] == 0 and cols[0, -1] == 99  # spans the whole run
    assert np.all(np.diff(cols[0]) > 0)
    tr = Trail(2, capacity=10, min_step=0.5)
    for k in range(30):
        tr.append(np.array([k * 1.0, 0.0]))
        tr.append(np.array([k * 1.0 + 0.1, 0.0]))  # too close: skipped
    assert tr.total == 30 and tr.first == 20
    assert np.array_equal(tr.points(0)[:, 0], np.arange(20, 30))


def test_headless_session_thread_runs_and_stops():
    setup = point_mass_setup([(2.0, 3.0)], (18.0, 13.5), [Circle((10.0, 8.5), 2.5)])
    session = Session(None, [], from_setup(setup), fps=60).start()
    assert session.ready.wait(5)
    session.put(c.Play())
    wait_for(lambda: session.state.sim.t > 0.2, timeout=30, what="the run past t = 0.2 s")
    frames0 = session.frames
    # Frames keep coming while it plays (their rate: benchmarks.browser).
    wait_for(lambda: session.frames > frames0 + 2, timeout=30, what="more frames")
    timed = len(session.latencies)
    session.put(c.MoveObstacle(0, (12.0, 9.0)))

    def moved() -> bool:
        reference = session.state.setup.world.obstacles[0].shape.reference
        return bool(np.allclose(reference, [12.0, 9.0]))

    wait_for(moved, timeout=30, what="the obstacle at the dragged position")
    # The drag was applied, then the frame published and timed.
    wait_for(lambda: len(session.latencies) > timed, timeout=30, what="the drag's latency")
    assert 0.0 < session.latencies[-1] < 30.0
    session.stop()
    assert not session.alive and not session.errors
    names = [t.name for t in threading.enumerate()]
    assert session.name not in names


# -- drags: callbacks only make commands, the scene view tracks grabs -------------


def test_drag_callbacks_only_translate_the_event():
    def node_event(phase: str) -> object:
        return SimpleNamespace(phase=phase, start_position=(1, 2, 3), end_position=(4, 5, 6))

    begin = node_drag_command(node_event("start"), "obstacle", 2)  # type: ignore[arg-type]
    assert begin == c.BeginDrag("obstacle", 2, (1.0, 2.0, 3.0))
    assert node_drag_command(node_event("update"), "robot", 0) == c.Drag("robot", 0, (4, 5, 6))  # type: ignore[arg-type]
    assert node_drag_command(node_event("end"), "target", "g") == c.EndDrag(
        "target", "g", (4, 5, 6)
    )  # type: ignore[arg-type]
    gizmo = SimpleNamespace(phase="update", target=SimpleNamespace(position=np.array([7, 8, 9])))
    assert gizmo_drag_command(gizmo, "goal") == c.Drag("gizmo", "goal", (7.0, 8.0, 9.0))  # type: ignore[arg-type]


@pytest.fixture
def view() -> Iterator[tuple[SceneView, SessionState]]:
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        state = make_state()
        v = SceneView(server.scene, lambda cmd: None)
        v.build(state)
        v.update(state)
        yield v, state
    finally:
        server.stop()


def test_node_drag_moves_by_the_pointer_travel_from_the_grab(view):
    v, state = view
    assert v.drag(c.BeginDrag("obstacle", 0, (10.5, 8.0, 0.0))) is None  # grab, no move
    move = v.drag(c.Drag("obstacle", 0, (11.5, 9.0, 0.0)))
    assert move == c.MoveObstacle(0, (11.0, 9.5))  # reference (10, 8.5) + (1, 1)
    state.apply(move)
    v.update(state)  # the node follows; the grab stays where it was
    end = c.EndDrag("obstacle", 0, (12.5, 9.0, 0.0))
    move = v.drag(end)
    assert move == c.MoveObstacle(0, (12.0, 9.5), final=True) and move.issued == end.issued
    assert v.drag(c.Drag("obstacle", 0, (0.0, 0.0, 0.0))) is None  # ended
    v.drag(c.BeginDrag("target", "goal", (18.0, 13.5, 0.3)))
    assert v.drag(c.Drag("target", "goal", (17.0, 13.0, 0.3))) == c.MoveTarget("goal", (17.0, 13.0))
    v.drag(c.BeginDrag("robot", 1, (2.0, 12.0, 0.0)))
    assert v.drag(c.EndDrag("robot", 1, (3.0, 11.0, 0.0))) == c.MoveRobotStart(1, (3.0, 11.0), True)
    assert v.drag(c.BeginDrag("obstacle", 9, (0.0, 0.0, 0.0))) is None  # no such obstacle
    assert v.drag(c.Drag("obstacle", 9, (1.0, 0.0, 0.0))) is None


def test_gizmo_drag_moves_the_target_and_keeps_the_gizmo_where_the_user_put_it(view):
    v, state = view
    z = float(v.targets["goal"].position[2])
    move = v.drag(c.BeginDrag("gizmo", "goal", (17.0, 13.0, z)))
    assert move == c.MoveTarget("goal", (17.0, 13.0)) and v.dragging == {"goal"}
    v.targets["goal"].position = (16.0, 12.0, z)  # the browser moved it further
    v.update(state)  # the model still says (18, 13.5): the gizmo is left alone
    assert np.allclose(v.targets["goal"].position[:2], [16.0, 12.0])
    state.apply(v.drag(c.EndDrag("gizmo", "goal", (16.0, 12.0, z))))
    assert not v.dragging
    v.update(state)
    assert np.allclose(v.targets["goal"].position[:2], [16.0, 12.0])
    assert np.allclose(state.setup.world.targets["goal"].position, [16.0, 12.0])


# -- the status line and the Controller dropdown ("Ready for a class") --------------

ESCAPE = ROOT / "scenarios" / "ch2_escape_2d.json"  # three switching double integrators
DETOUR = ROOT / "scenarios" / "ch5_fig5_5_detour.json"  # one polar unicycle


def status_line(s: SessionState) -> str:
    return status_text(s).split("\n\n")[0]  # without the events


def test_status_line_counts_the_robots_at_their_goal_and_names_the_stage_s_robot():
    s = SessionState(catalog(), ESCAPE)
    assert status_line(s) == "**t = 0.00 s** · ❚❚ paused · 0/3 reached"
    s.apply(c.Step(count=5))
    assert status_line(s) == "**t = 0.05 s** · ❚❚ paused · r1: stage **A** · 0/3 reached"
    s.apply(c.SelectRobot(1))
    assert "· r2: stage **A** ·" in status_line(s)
    s.apply(c.Step(count=1170))  # t = 11.75 s: every robot in stage B (DEVELOPING.md)
    assert status_line(s) == "**t = 11.75 s** · ❚❚ paused · r2: stage **B** · 0/3 reached"
    reached = s.sim.time_to_goal  # the run's statistics, set here as a run would
    reached[2] = 0.04
    assert status_line(s).endswith("· r2: stage **B** · 1/3 reached")
    reached[0] = 0.03
    assert status_line(s).endswith("· 2/3 reached") and "✓" not in status_line(s)
    reached[1] = 0.05
    assert status_line(s).endswith("· ✓ 3/3 reached")
    s.sim.collided[0] = True
    assert status_line(s).endswith("· ⚠ **1 collided** · ✓ 3/3 reached")


def test_controller_dropdown_offers_only_what_the_robot_models_can_run():
    s = SessionState(catalog(), ESCAPE)
    fit = [k for k in CONTROLLERS if k != "polar"]
    assert controller_options(s.setup) == fit and "time_varying" in fit
    assert controller_options() == list(CONTROLLERS)  # no scenario: every controller
    why = (
        "robot r1: controller 'polar' outputs twist commands, which the "
        "'double_integrator' model cannot execute"
    )
    assert controller_choices(s.setup) == {**{k: None for k in fit}, "polar": why}
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        panel = Panel(server.gui, s, lambda cmd: None)
        panel.sync(s)
        assert list(panel.controller.options) == fit and panel.controller.value == "switching"
        assert f"**polar**: {why}" in panel.controller_unfit.content
        # A scenario of unicycles: polar is offered, and the dropdown is on it.
        label = next(ch.label for ch in s.choices if ch.path.name == DETOUR.name)
        s.apply(c.LoadScenario(label))
        panel.sync(s)
        assert s.controller_kind() == "polar"
        assert list(panel.controller.options) == controller_options(s.setup)
        assert "polar" in panel.controller.options and panel.controller.value == "polar"
        assert "**polar**" not in panel.controller_unfit.content
    finally:
        server.stop()
