"""What a scene opens framed on (sandbox/report/framing.py): every shipped scenario's
robots and obstacles with a margin, not the whole bounds; a scenario's ``view``; a
camera that shows exactly what the frame says."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from sandbox.report.framing import (
    ASPECT,
    FIT,
    MAX_ROBOT_DIAMETERS,
    Frame,
    camera_pose,
    focus_extent,
    run_extent,
    scene_frame,
    shown_span,
    world_extent,
)
from sandbox.report.style import Scale
from sandbox.scenario import Scenario, View, load_scenario, parse_scenario
from sandbox.sim.engine import Setup
from sandbox.sim.setup import setup_from_scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.json"))
CH6 = [p for p in SCENARIOS if p.stem.startswith("ch6_")]
#: The views proposed for the Ch. 6 files (the team at the start, 400 m across).
VIEWS = {
    "ch6_fig6_5_single": View(center=(7000.0, -1000.0), width=400.0),
    "ch6_fig6_6_formation": View(center=(1850.0, -1000.0), width=400.0),
    "ch6_fig6_9_moving": View(center=(1850.0, -1000.0), width=400.0),
}


@cache
def loaded(path: Path) -> tuple[Scenario, Setup]:
    scenario = load_scenario(path)
    return scenario, setup_from_scenario(scenario)


def shown(frame: Frame, aspect: float = ASPECT) -> tuple[np.ndarray, np.ndarray]:
    return frame.shown(aspect)


def visible_width(pose_fov: float, dist: float, aspect: float) -> float:
    """World width a top-down camera at ``dist`` shows across a picture of ``aspect``."""
    return 2.0 * dist * float(np.tan(pose_fov / 2.0)) * aspect


def test_every_shipped_scenario_is_covered() -> None:
    assert len(SCENARIOS) >= 19
    assert [p.stem for p in CH6] == [
        "ch6_fig6_5_single",
        "ch6_fig6_6_formation",
        "ch6_fig6_9_moving",
    ]


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_the_frame_holds_every_robot_start_with_a_margin(path: Path) -> None:
    scenario, setup = loaded(path)
    for view in {scenario.view, VIEWS.get(path.stem)}:
        lo, hi = shown(scene_frame(setup, view))
        side = hi - lo
        for r in setup.robots:
            p = np.asarray(r.x0[:2], dtype=float)
            room = float(r.model_params.radius) + 0.05 * float(np.min(side))
            assert np.all(p - lo >= room) and np.all(hi - p >= room), (view, r.id, p, lo, hi)


@pytest.mark.parametrize(
    "path", [p for p in SCENARIOS if not p.stem.startswith("ch6_")], ids=lambda p: p.stem
)
def test_without_a_view_the_frame_holds_every_obstacle_with_a_margin(path: Path) -> None:
    scenario, setup = loaded(path)
    assert scenario.view is None
    frame = scene_frame(setup)
    f_lo, f_hi = frame.lo[:2], frame.hi[:2]
    m_lo, m_hi = focus_extent(setup)
    margin = (FIT - 1.0) / 2.0 * (m_hi[:2] - m_lo[:2])
    for o in setup.world.obstacles:
        o_lo, o_hi = (np.asarray(b, dtype=float)[:2] for b in o.shape.bounds())
        assert np.all(o_lo - f_lo >= margin - 1e-9), (o.id, o_lo, f_lo)
        assert np.all(f_hi - o_hi >= margin - 1e-9), (o.id, o_hi, f_hi)
    # and every target over the run: a moving target's path is what the robot follows
    for g in setup.world.targets.values():
        for t in np.linspace(0.0, setup.config.duration, 50):
            p = np.asarray(g.at(float(t)).position, dtype=float)[:2]
            assert np.all(p >= f_lo) and np.all(p <= f_hi), (g.id, t, p)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_the_frame_is_never_larger_than_the_run(path: Path) -> None:
    scenario, setup = loaded(path)
    frame = scene_frame(setup, scenario.view)
    r_lo, r_hi = run_extent(setup)
    r = max((float(rb.model_params.radius) for rb in setup.robots), default=0.0)
    assert float(np.max(frame.size)) <= FIT * (float(np.max(r_hi - r_lo)) + 2.0 * r) + 1e-9


@pytest.mark.parametrize("path", CH6, ids=lambda p: p.stem)
def test_ch6_opens_on_its_agents_much_smaller_than_the_bounds(path: Path) -> None:
    scenario, setup = loaded(path)
    b_lo, b_hi = (np.asarray(b, dtype=float) for b in setup.world.bounds)
    assert scenario.view == VIEWS[path.stem]  # the file's own view
    for view in (scenario.view, None):  # the file's view, and the automatic framing
        lo, hi = shown(scene_frame(setup, view))
        side = hi - lo
        assert float(np.max(side)) <= float(np.max(b_hi - b_lo)) / 20.0, (view, side)
        # a 2-m robot at least 1/130 of the width: 8 px on a 1,050-px canvas
        r = min(float(rb.model_params.radius) for rb in setup.robots)
        assert float(side[0]) <= MAX_ROBOT_DIAMETERS * 2.0 * r * FIT, (view, side)


@pytest.mark.parametrize("path", CH6, ids=lambda p: p.stem)
def test_a_ch6_file_with_its_view_frames_on_it(path: Path) -> None:
    doc = json.loads(path.read_text())
    view = VIEWS[path.stem]
    assert doc["view"] == {"center": list(view.center), "width": view.width}
    scenario = parse_scenario(json.dumps(doc))
    assert scenario.view == view
    frame = scene_frame(setup_from_scenario(scenario), scenario.view)
    assert frame == Frame(view.center, (400.0, 0.0))


def test_ch4_is_framed_on_its_path_not_its_bounds() -> None:
    """Ch. 4: the leader's path (1, 1) → (25, 25) and the obstacles near it fill the view."""
    _, setup = loaded(ROOT / "scenarios" / "ch4_fig4_7_static.json")
    frame = scene_frame(setup)
    assert frame.center == pytest.approx((12.5, 12.5), abs=1e-9)
    # the box (0, 0)–(25, 25) (the robot of radius 1 at (1, 1), the leader's path to
    # (25, 25)), a robot radius on every side, then 7 %
    assert frame.size == pytest.approx(((25.0 + 2.0) * FIT,) * 2, rel=1e-9)
    b_lo, b_hi = (np.asarray(b, dtype=float) for b in setup.world.bounds)
    assert frame.size[0] < 0.95 * FIT * float(b_hi[0] - b_lo[0])


def test_a_view_is_shown_exactly_width_metres_across() -> None:
    _, setup = loaded(ROOT / "scenarios" / "ch6_fig6_6_formation.json")
    view = View(center=(1850.0, -1000.0), width=400.0)
    frame = scene_frame(setup, view)
    assert frame.center == (1850.0, -1000.0)
    assert frame.size == pytest.approx((400.0, 0.0))
    for aspect in (0.8, 1.2, 1.6, 2.5):
        pose = camera_pose(frame, aspect)
        dist = pose.position[2] - pose.look_at[2]
        assert visible_width(pose.fov, dist, aspect) == pytest.approx(400.0, rel=1e-9)
        assert pose.look_at == pytest.approx((1850.0, -1000.0, 0.0))
        # the same through world_extent, as the browser's tab frames it
        pose2 = camera_pose(world_extent(setup, view=view), aspect)
        assert pose2.position == pytest.approx(pose.position)


def test_camera_pose_keeps_a_box_within_the_picture_with_its_margin() -> None:
    box = (np.array([0.0, 0.0]), np.array([100.0, 20.0]))
    for aspect in (1.0, 1.4, 6.0):
        pose = camera_pose(box, aspect)
        dist = pose.position[2] - pose.look_at[2]
        width = visible_width(pose.fov, dist, aspect)
        assert width >= 100.0 * FIT - 1e-9
        assert width / aspect >= 20.0 * FIT - 1e-9
        assert min(width - 100.0 * FIT, width / aspect - 20.0 * FIT) == pytest.approx(0, abs=1e-9)


def test_a_3d_view_orbits_its_centre() -> None:
    _, setup = loaded(ROOT / "scenarios" / "ch2_escape_3d.json")
    view = View(center=(1.0, 2.0, 3.0), width=10.0)
    pose = camera_pose(scene_frame(setup, view))
    assert pose.look_at == (1.0, 2.0, 3.0)
    assert float(np.linalg.norm(np.subtract(pose.position, pose.look_at))) == pytest.approx(
        10.0 * float(np.linalg.norm([1.1, -1.5, 0.9]))
    )


def test_a_tiny_robot_in_a_huge_world_is_framed_on_its_sensor_range() -> None:
    doc = json.loads((ROOT / "scenarios" / "round_obstacle.json").read_text())
    doc["bounds"] = {"min": [-5000, -5000], "max": [5000, 5000]}
    doc["obstacles"].append({"id": "far", "shape": "circle", "center": [4000, 4000], "radius": 10})
    setup = setup_from_scenario(parse_scenario(json.dumps(doc)))
    (robot,) = setup.robots
    rs = float(robot.model_params.sensor_range)
    lo, hi = world_extent(setup)
    p = np.asarray(robot.x0[:2])
    assert np.all(lo <= p - rs) and np.all(hi >= p + rs)
    assert float(np.max(hi - lo)) < 60.0  # not the 4-km reach of the far obstacle


def test_scale_follows_what_is_shown() -> None:
    _, setup = loaded(ROOT / "scenarios" / "ch6_fig6_6_formation.json")
    view = VIEWS["ch6_fig6_6_formation"]
    span = shown_span(setup, view)
    assert span == pytest.approx(400.0)
    scale = Scale(span, 2.0)
    assert scale.gizmo == pytest.approx(24.0)  # not the 1-km gizmo of the 17-km bounds
    assert scale.marker == pytest.approx(4.8)
    lo, hi = scene_frame(setup, view).shown(ASPECT)
    assert Scale.shown(lo, hi, 2.0) == scale


def test_ch4_moving_obstacles_count_where_they_are_at_the_start() -> None:
    """Fig. 4.8: m1 drifts to y = -22 after the vehicle has passed; the frame stays on the
    leader's path and the obstacles as the scene opens (the old frame reached y = -23)."""
    _, setup = loaded(ROOT / "scenarios" / "ch4_fig4_8_moving.json")
    lo, hi = scene_frame(setup).lo, scene_frame(setup).hi
    assert lo[1] > -5.0
    assert hi[0] > 36.0  # m3 waits at (35, 15), radius 1, outside the bounds at t = 0
    r_lo, _ = run_extent(setup)
    assert r_lo[1] < -20.0
