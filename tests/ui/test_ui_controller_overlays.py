"""The overlays a controller's spec declares, and how the browser draws them (no browser).

The spec declares its telemetry channels and overlays (:mod:`sandbox.core.controllers.channels`);
:class:`~sandbox.ui.overlay_source.OverlaySource` turns them into items and
:class:`~sandbox.ui.tracks.TrackView` into viser nodes, whatever the controller.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import viser
from pydantic import BaseModel, ConfigDict

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.controllers.channels import (
    Channel,
    CircleAbout,
    ClearanceRings,
    LevelCurve,
    Marker,
    Ring,
    point,
)
from sandbox.core.controllers.registry import ControllerSpec
from sandbox.core.geometry import Circle
from sandbox.core.types import Command, Telemetry
from sandbox.report.style import Scale
from sandbox.scenario.load import parse_scenario
from sandbox.session.loader import from_setup, load
from sandbox.session.state import SessionState
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario
from sandbox.ui.fieldview import FieldView
from sandbox.ui.overlay_source import OverlaySource, dashed
from sandbox.ui.scene import SceneView
from sandbox.ui.teach import legend
from tests.browser_util import free_port
from tests.engine_util import point_mass_setup

ROOT = Path(__file__).resolve().parents[2]
#: Scalars the engine adds to every telemetry (sandbox.sim.stats.with_usage).
ENGINE_SCALARS = {"turn_rate", "wheel_speed", "limits_active"}
#: One shipped scenario per controller.
SCENARIOS = {
    "pfm": "ch2_example2_local_min.json",
    "switching": "ch2_escape_2d.json",
    "time_varying": "ch3_fig3_7.json",
    "tracking": "ch4_fig4_8_moving.json",
    "polar": "ch5_fig5_7_moving_obstacles.json",
    "formation": "ch6_fig6_6_formation.json",
}


def _state(name: str, **gains: object) -> SessionState:
    """A session on scenario ``name`` with its robots' gains changed, one step taken."""
    doc = json.loads((ROOT / "scenarios" / name).read_text())
    for robot in doc["robots"]:
        robot["controller"].update(gains)
    setup = setup_from_scenario(parse_scenario(json.dumps(doc)), duration=5.0)
    state = SessionState([], from_setup(setup, title=name))
    assert state.sim is not None
    state.sim.step()
    state.sample()
    return state


def _scale(state: SessionState) -> Scale:
    assert state.setup is not None
    lo, hi = (np.asarray(b, dtype=float) for b in state.setup.world.bounds)
    return Scale(float(np.max(hi - lo)), state.robot_radius(0))


def _radii(points: np.ndarray) -> np.ndarray:
    """Distances of every segment end from the node origin (a ring's radius)."""
    return np.linalg.norm(np.asarray(points, dtype=float)[:, :, :2], axis=2).ravel()


# -- the declarations -------------------------------------------------------------


@pytest.mark.parametrize("kind", sorted(SCENARIOS))
def test_every_telemetry_key_is_a_declared_channel(kind: str) -> None:
    doc = json.loads((ROOT / "scenarios" / SCENARIOS[kind]).read_text())
    sim = Simulation(setup_from_scenario(parse_scenario(json.dumps(doc)), duration=1.0))
    for _ in range(3):
        sim.step()
    spec = CONTROLLERS[kind]
    declared = {(c.kind, c.name) for c in spec.channels}
    for group, tel in zip(sim.groups, sim.telemetry, strict=True):
        assert group.controller is spec and tel is not None
        tables = {
            "point": tel.points,
            "scalar": {k: v for k, v in tel.scalars.items() if k not in ENGINE_SCALARS},
            "ring": tel.rings,
            "segments": tel.segments,
            "contour": tel.contours,
            "event": tel.events,
        }
        reported = {(k, name) for k, table in tables.items() for name in table}
        assert reported - declared == set(), f"{kind} reports undeclared channels"


def test_a_spec_refuses_an_overlay_of_an_undeclared_channel() -> None:
    base = CONTROLLERS["pfm"]
    with pytest.raises(ValueError, match="'qx'"):
        replace(base, overlays=(Marker("qx"),))
    with pytest.raises(ValueError, match="ring channel 'r'"):
        replace(base, channels=(point("q", "q"),), overlays=(CircleAbout("q", "r"),))
    with pytest.raises(ValueError, match="declares a channel twice"):
        replace(base, channels=(point("q", "q"), point("q", "again")))


def test_the_tracking_and_polar_specs_track_the_distance_to_the_target() -> None:
    """Their ``tracked`` channel is the distance plot's data: ‖qr − qg‖ as the step saw it."""
    for kind, name in (("tracking", "ch4_fig4_8_moving.json"), ("polar", "ch5_fig5_5_detour.json")):
        state = _state(name, hysteresis=0.0) if kind == "polar" else _state(name)
        for _ in range(30):
            assert state.sim is not None
            before = state.sim.positions()[0] - state.sim.goals()[0]
            state.sim.step()
            state.sample()
        spec = CONTROLLERS[kind]
        assert spec.tracked is not None and spec.channel(spec.tracked, "scalar") is not None
        tel = state.telemetry_of(0)
        assert tel is not None
        plotted = state.plots[0].columns()[-1, -1]  # the "distance" plot column
        assert plotted == tel[0].scalars[spec.tracked][tel[1]]
        assert plotted == pytest.approx(float(np.linalg.norm(before)), rel=1e-9)
        assert plotted > 0.0


# -- the overlay source ---------------------------------------------------------


def test_tracking_rings_sit_at_the_switch_and_its_hysteresis_band() -> None:
    """Fig. 4.8 with h = 0.3 m: rings at clearance D and D + h about every obstacle,
    i.e. radii Roi + R + D and Roi + R + D + h, following the moving obstacles."""
    state = _state("ch4_fig4_8_moving.json")
    assert state.setup is not None and state.sim is not None
    params = state.setup.robots[0].controller_params
    D, h, R = params.D, params.hysteresis, state.robot_radius(0)  # type: ignore[attr-defined]
    assert (D, h, R) == (1.0, 0.3, 1.0)
    for _ in range(200):  # 2 s: the movers have moved
        state.sim.step()
    items = {i.key: i for i in OverlaySource().items(state, _scale(state))}
    shapes, _, _ = state.setup.world.shapes_at(state.sim.t)
    assert len(shapes) == 6
    for j, shape in enumerate(shapes):
        assert isinstance(shape, Circle)
        entry, leave = items[f"rings/0/{j}/0"], items[f"rings/0/{j}/1"]
        np.testing.assert_allclose(entry.position[:2], shape.center, atol=1e-12)
        np.testing.assert_allclose(leave.position[:2], shape.center, atol=1e-12)
        assert entry.points is not None and leave.points is not None
        np.testing.assert_allclose(_radii(entry.points), shape.radius + R + D, rtol=1e-3)
        np.testing.assert_allclose(_radii(leave.points), shape.radius + R + D + h, rtol=1e-3)
        # The exit ring is dashed: its segments cover about half the circumference.
        length = np.linalg.norm(leave.points[:, 1] - leave.points[:, 0], axis=1).sum()
        assert length == pytest.approx(np.pi * (shape.radius + R + D + h), rel=0.1)
    assert f"rings/0/{len(shapes)}/0" not in items and "rings/0/0/2" not in items


def test_polar_band_follows_the_hysteresis_gain() -> None:
    """Fig. 5.5: avoidance from clearance Do = 1 m; with h = 0.5 m it ends at Do + h."""
    plain = _state("ch5_fig5_5_detour.json", hysteresis=0.0)  # the thesis's switch
    literal = {i.key for i in OverlaySource().items(plain, _scale(plain))}
    assert "rings/0/0/0" in literal and "rings/0/0/1" not in literal  # h = 0: one ring
    state = _state("ch5_fig5_5_detour.json", hysteresis=0.5)
    items = {i.key: i for i in OverlaySource().items(state, _scale(state))}
    assert state.setup is not None
    shape = state.setup.world.obstacles[0].shape
    assert isinstance(shape, Circle) and shape.radius == 1.0
    R = state.robot_radius(0)
    for r, clearance in ((0, 1.0), (1, 1.5)):
        points = items[f"rings/0/0/{r}"].points
        assert points is not None
        np.testing.assert_allclose(_radii(points), shape.radius + R + clearance, rtol=1e-3)


def test_dashes_take_every_other_stretch() -> None:
    seg = np.zeros((100, 2, 3))
    seg[:, 0, 0] = np.arange(100) * 0.1
    seg[:, 1, 0] = seg[:, 0, 0] + 0.1
    kept = dashed(seg, 1.0)  # 10 stretches of 1 m, 5 kept
    assert len(kept) == 50
    assert kept[0, 0, 0] == 0.0 and kept[10, 0, 0] == pytest.approx(2.0)


# -- a controller defined here: its overlays show with no UI edit --------------------


class _Gains(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")
    band: float = 0.4


@dataclass(frozen=True)
class _Nothing:
    pass


def _step(state, world, t, params, memory):  # type: ignore[no-untyped-def]
    n = state.n
    beacon = state.position + np.array([1.0, 0.0])
    tel = Telemetry(
        np.zeros(n, dtype=np.int64),
        ("on",),
        np.zeros(n),
        points={"beacon": beacon},
        rings={"beacon": np.full(n, 0.75)},
    )
    return Command("accel", np.zeros_like(state.position)), memory, tel


BEACON = ControllerSpec(
    kind="beacon",
    title="Test: a beacon ahead of the robot",
    chapter="test",
    params=_Gains,
    output="accel",
    dims=frozenset({2}),
    stage_names=("on",),
    init=lambda state, world, params: _Nothing(),
    step=_step,
    channels=(
        point("beacon", "beacon b (test)", (1, 2, 3)),
        Channel("beacon", "ring", "beacon range", (4, 5, 6), "m"),
    ),
    overlays=(
        Marker("beacon"),
        CircleAbout("beacon", "beacon"),
        ClearanceRings("test band", lambda p: (Ring(p.band, "in"),), (7, 8, 9)),
    ),
)


@pytest.fixture
def beacon_view() -> Iterator[tuple[SceneView, SessionState]]:
    setup = point_mass_setup([(2.0, 3.0)], (18.0, 13.5), [Circle((10.0, 8.5), 2.5)])
    robots = tuple(replace(r, controller=BEACON, controller_params=_Gains()) for r in setup.robots)
    state = SessionState([], from_setup(replace(setup, robots=robots), title="beacon"))
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        view = SceneView(server.scene, lambda cmd: None)
        view.build(state)
        assert state.sim is not None
        state.sim.step()
        state.sample()
        view.update(state)
        yield view, state
    finally:
        server.stop()


def test_the_generic_renderer_draws_a_new_controllers_overlays(beacon_view) -> None:
    view, state = beacon_view
    nodes = view.tracks.nodes
    assert set(nodes) == {"0/beacon", "0/circle/beacon", "rings/0/0/0"}
    assert state.sim is not None
    want = state.sim.positions()[0] + [1.0, 0.0]
    dot = nodes["0/beacon"]
    assert isinstance(dot, viser.IcosphereHandle) and dot.visible
    np.testing.assert_allclose(np.asarray(dot.position)[:2], want)
    circle = nodes["0/circle/beacon"]
    assert isinstance(circle, viser.LineSegmentsHandle)
    np.testing.assert_allclose(np.asarray(circle.position)[:2], want)
    np.testing.assert_allclose(_radii(circle.points), 0.75, rtol=1e-6)
    ring = nodes["rings/0/0/0"]
    assert isinstance(ring, viser.LineSegmentsHandle)
    np.testing.assert_allclose(np.asarray(ring.position)[:2], (10.0, 8.5))
    R = state.robot_radius(0)
    np.testing.assert_allclose(_radii(ring.points), 2.5 + R + 0.4, rtol=1e-3)
    assert tuple(np.asarray(ring.colors).reshape(-1, 3)[0]) == (7, 8, 9)
    # The dot moves with the telemetry; nothing is re-sent when nothing changed.
    for _ in range(50):
        state.sim.step()
    state.sample()
    before = view.tracks.drawn["rings/0/0/0"]
    view.update(state)
    want = state.sim.positions()[0] + [1.0, 0.0]
    np.testing.assert_allclose(np.asarray(dot.position)[:2], want)
    assert view.tracks.drawn["rings/0/0/0"] is before
    # The beacon's label is laid out with the robot's: its handle holds its placement.
    layout, key = view.layout, ("telemetry", "0/beacon")
    assert key in layout.tracked and ("scene", ("robot", 0)) in layout.placed
    assert layout.overlaps() == []
    label = view.tracks.dot_labels["0/beacon"]
    assert tuple(np.asarray(label.position)[:2]) == layout.placed[key].offset
    assert label.anchor == layout.placed[key].anchor
    # The telemetry toggle hides every declared overlay (and frees its label's place).
    state.overlays["telemetry"] = False
    view.update(state)
    assert not any(node.visible for node in nodes.values())
    assert key not in layout.tracked and key not in layout.placed
    state.overlays["telemetry"] = True
    view.update(state)
    assert all(node.visible for node in nodes.values())
    assert key in layout.placed and layout.overlaps() == []


def test_the_legend_lists_the_declared_markers_and_bands() -> None:
    text = legend()
    for spec in CONTROLLERS.values():
        for overlay in spec.overlays:
            if isinstance(overlay, Marker):
                ch = spec.channel(overlay.point, "point")
                assert ch is not None and ch.label.split(" (")[0] in text
            elif isinstance(overlay, ClearanceRings):
                assert overlay.label in text
    level = [o for o in CONTROLLERS["switching"].overlays if isinstance(o, LevelCurve)]
    assert level == [LevelCurve("repulsive", "planned_goal")]


class _RecordingScene:
    """Stands in for ``viser.SceneApi``: records every call, returns plain handles."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple, dict]] = []

    def __getattr__(self, name: str):  # type: ignore[no-untyped-def]
        def record(*args, **kwargs):  # type: ignore[no-untyped-def]
            self.calls.append((name, args, kwargs))
            return SimpleNamespace(name=args[0] if args else None, visible=True)

        return record


def test_the_level_curve_overlay_follows_the_planned_goal_in_stage_b() -> None:
    """Ch. 2 stage B: switching's LevelCurve("repulsive", "planned_goal") draws the level
    of Pr the telemetry reports, the component through the planned goal qp (2.3.3)."""
    loaded = load(ROOT / "scenarios" / "ch2_escape_2d.json")
    one = replace(loaded.setup, robots=loaded.setup.robots[:1])  # r1 alone: a third of the work
    state = SessionState([], replace(loaded, setup=one))
    assert state.sim is not None
    while state.sim.t < 12.5:  # r1 is trapped at t ≈ 11.7 s
        state.sim.step()
    tel = state.telemetry_of(0)
    assert tel is not None
    level = float(tel[0].contours["repulsive"][tel[1]])
    qp = tel[0].points["planned_goal"][tel[1]]
    assert np.isfinite(level) and np.all(np.isfinite(qp))
    scene = _RecordingScene()
    field = FieldView(scene)  # type: ignore[arg-type]
    field.update(state)
    drawn = [a for name, a, _ in scene.calls if name == "add_line_segments" and "highlight" in a[0]]
    assert [a[0] for a in drawn] == ["/sandbox/field/highlight_repulsive"]
    assert field._highlight == {"repulsive": level}
    assert field.grid is not None
    cell = float(field.grid.x[1] - field.grid.x[0])
    pts = np.asarray(drawn[0][1], dtype=float)[:, :, :2].reshape(-1, 2)
    assert np.min(np.linalg.norm(pts - qp, axis=1)) < cell
