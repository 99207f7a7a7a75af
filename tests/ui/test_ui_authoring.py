"""Scenario authoring without a browser: edits, validation, undo/redo, save, upload."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sandbox.scenario import load_scenario
from sandbox.session import authoring as a
from sandbox.session import commands as c
from sandbox.session import edit_commands as e
from sandbox.session.loader import catalog
from sandbox.session.savefiles import SaveError, save, save_path
from sandbox.session.state import SessionState
from sandbox.session.undo import History

ROOT = Path(__file__).resolve().parents[2]
ESCAPE = ROOT / "scenarios" / "ch2_escape_2d.json"
ROUND = ROOT / "scenarios" / "round_obstacle.json"


def down(x: float, y: float) -> e.SceneClick:
    """A click straight down on (x, y) of a 2-D scene."""
    return e.SceneClick((x, y, 50.0), (0.0, 0.0, -1.0))


def state(path: Path = ESCAPE, workdir: Path | None = None) -> SessionState:
    return SessionState(catalog(workdir=workdir), path, workdir=workdir)


def test_add_a_circle_by_clicking_then_undo_and_redo():
    s = state()
    n = len(s.setup.world.obstacles)
    s.apply(e.Arm("circle"))
    s.apply(down(20.0, 20.0))
    doc = s.document
    assert len(s.setup.world.obstacles) == n + 1 and not s.notices
    new = doc.data["obstacles"][-1]
    assert new == {"id": "circle1", "shape": "circle", "center": [20.0, 20.0], "radius": 2.0}
    assert doc.selected == ("obstacles", n) and doc.armed is None
    assert np.allclose(s.setup.world.obstacles[-1].shape.reference, [20.0, 20.0])
    s.apply(e.Undo())
    assert len(s.setup.world.obstacles) == n and len(doc.data["obstacles"]) == n
    s.apply(e.Redo())
    assert len(s.setup.world.obstacles) == n + 1


def test_an_edit_that_makes_the_scenario_invalid_is_refused_with_the_validate_message():
    s = state()
    before = s.document.data
    s.apply(e.Arm("circle"))
    s.apply(down(1.0, 1.0))  # on robot r1's start
    assert s.document.data is before and len(s.setup.world.obstacles) == 9
    notice = s.notices[-1]
    assert notice.title.startswith("Refused: add obstacle circle1")
    assert notice.body == (
        "robots[0].start.position: robot r1 starts inside or touching obstacle circle1 "
        "(clearance -2.5 m)"
    )
    # The same message as validating the file would give.
    bad = a.add_obstacle(before, "circle", (1.0, 1.0))
    from sandbox.scenario import ScenarioError, validate_scenario

    with pytest.raises(ScenarioError) as exc:
        validate_scenario(bad)
    assert exc.value.faults == [notice.body]


def test_a_self_intersecting_polygon_is_refused():
    s = state(ROUND)
    s.apply(e.Arm("polygon"))
    for p in ((2.0, 2.0), (6.0, 6.0), (6.0, 2.0), (2.0, 6.0)):  # a bow tie
        s.apply(down(*p))
    assert s.document.vertices == [(2.0, 2.0), (6.0, 6.0), (6.0, 2.0), (2.0, 6.0)]
    s.apply(e.FinishPolygon())
    assert "polygon is not simple" in s.notices[-1].body
    assert s.notices[-1].body.startswith("obstacles[1].vertices:")
    assert len(s.document.data["obstacles"]) == 1
    s.document.vertices = [(2.0, 2.0), (6.0, 2.0), (6.0, 6.0)]
    s.apply(e.FinishPolygon())
    assert s.document.data["obstacles"][-1]["vertices"] == [[2.0, 2.0], [6.0, 2.0], [6.0, 6.0]]


def test_exact_fields_delete_model_controller_robots_and_targets():
    s = state(ROUND)
    doc = s.document
    s.apply(e.SetFields("obstacles", 0, (("radius", 1.25),)))
    assert s.setup.world.obstacles[0].shape.radius == 1.25
    s.apply(e.SetFields("obstacles", 0, (("radius", -1.0),)))
    assert s.notices[-1].body == "obstacles[0].radius: must be > 0"
    assert doc.data["obstacles"][0]["radius"] == 1.25
    s.apply(e.Arm("target"))
    s.apply(down(3.0, 15.0))
    assert "goal1" in s.setup.world.targets
    s.apply(e.Arm("robot"))
    s.apply(down(2.0, 15.0))
    assert [r.id for r in s.setup.robots] == ["r1", "r2"] and s.sim.t == 0.0
    s.apply(e.SetFields("robots", 1, (("target", "goal1"),)))
    assert s.setup.robots[1].target == "goal1"
    s.apply(e.SetRobotModel(1, "unicycle"))
    assert s.setup.robots[1].model.kind == "unicycle"
    s.apply(e.SetRobotController(1, "polar"))
    assert s.setup.robots[1].controller.kind == "polar"
    s.apply(e.SetRobotModel(1, "double_integrator"))  # polar cannot drive a point mass
    assert "robots[1].controller.kind" in s.notices[-1].body
    assert s.setup.robots[1].model.kind == "unicycle"
    s.apply(e.Delete("targets", 1))  # r2 goes to it
    assert "robots[1].target: unknown target 'goal1'" in s.notices[-1].body
    s.apply(e.Delete("robots", 1))
    s.apply(e.Delete("targets", 1))
    assert [r.id for r in s.setup.robots] == ["r1"] and list(s.setup.world.targets) == ["goal"]
    for _ in range(9):
        s.apply(e.Undo())
    assert doc.data == json.loads(ROUND.read_text()) and not doc.history.can_undo


def test_a_drag_that_ends_with_a_start_inside_an_obstacle_snaps_back():
    s = state()
    ref = np.array(s.setup.world.obstacles[2].shape.reference)  # twin_n
    s.apply(c.MoveObstacle(2, (10.0, 20.0)))  # mid-drag: not checked yet
    assert np.allclose(s.setup.world.obstacles[2].shape.reference, (10.0, 20.0))
    s.apply(c.MoveObstacle(2, (12.0, 21.0), final=True))  # a valid end
    assert s.document.data["obstacles"][2]["center"] == [12.0, 21.0]
    s.apply(c.MoveObstacle(2, (7.0, 36.0), final=True))  # onto r3's start
    assert "robots[2].start.position: robot r3 starts inside" in s.notices[-1].body
    assert np.allclose(s.setup.world.obstacles[2].shape.reference, (12.0, 21.0))
    s.apply(e.Undo())
    assert np.allclose(s.setup.world.obstacles[2].shape.reference, ref)


def test_gains_and_controller_follow_into_the_document_and_merge_in_undo():
    s = state()
    s.apply(c.SetGain("k2", 120.0))
    s.apply(c.SetGain("k2", 130.0))
    ctrl = s.document.data["robots"][0]["controller"]
    assert ctrl == {"kind": "switching", "k2": 130.0} or ctrl["k2"] == 130.0
    assert len(s.document.history) == 1  # one step for the run of k2 edits
    s.apply(c.SetController("pfm"))
    assert all(r["controller"]["kind"] == "pfm" for r in s.document.data["robots"])
    s.apply(e.Undo())
    s.apply(e.Undo())
    assert s.setup.robots[0].controller_params.k2 == 100.0


def test_history_keeps_at_least_fifty_steps():
    h = History()
    docs = [{"n": i} for i in range(120)]
    for i in range(1, 120):
        h.push(docs[i - 1], f"edit {i}")
    assert len(h) == 100
    current = docs[119]
    for _ in range(100):
        step = h.undo(current)
        assert step is not None
        current = step.doc
    assert current == docs[19] and h.undo(current) is None


@pytest.mark.parametrize(
    "name",
    ["../../etc/x", "/etc/passwd", "a/b", "x.y", "a b", "..", "", "é", "a" * 65, "ch2_escape_2d"],
)
def test_names_that_are_refused(tmp_path: Path, name: str):
    with pytest.raises(SaveError):
        save_path(tmp_path / "work", name)


def test_save_writes_valid_json_in_the_work_folder_only(tmp_path: Path):
    work = tmp_path / "work"
    s = state(workdir=work)
    s.apply(e.Arm("circle"))
    s.apply(down(20.0, 20.0))
    s.apply(e.Save("../../etc/x"))
    assert "cannot save as '../../etc/x'" in s.notices[-1].title + s.notices[-1].body
    assert not work.exists() and not (tmp_path / "etc").exists()
    s.apply(e.Save("my_scene"))
    path = work / "my_scene.json"
    assert [p.name for p in work.iterdir()] == ["my_scene.json"]  # no temporary left
    scenario = load_scenario(path)
    assert scenario.name == "my_scene" and scenario.obstacles[-1].id == "circle1"
    assert s.scenario_label == "Saved · Escaping local minima (Fig. 2.9/2.10) (my_scene.json)"
    assert s.choices_rev == 1 and s.choices[-1].path == path
    # A new tab lists it, and loading it shows the circle.
    s2 = state(workdir=work)
    s2.apply(c.LoadScenario(s.scenario_label))
    assert s2.setup.world.obstacles[-1].id == "circle1"
    with pytest.raises(SaveError) as exc:
        save(work, "bad", {"version": 1})
    assert exc.value.faults and not (work / "bad.json").exists()


def test_upload_valid_and_invalid(tmp_path: Path):
    s = state()
    before = s.setup
    bad = {"version": 1, "name": "Bad!", "dimension": 2, "bounds": {"min": [0, 0], "max": [1]}}
    s.apply(e.Upload("bad.json", json.dumps(bad).encode()))
    assert s.setup is before and s.error is not None
    for fault in ("name: must match", "bounds.max: expected 2 coordinates"):
        assert fault in s.error
    s.apply(e.Upload("round.json", ROUND.read_bytes()))
    assert s.setup is not before and s.loaded.name == "round-obstacle" and s.error is None
    s.apply(e.Download())
    name, content = s.document.downloads[-1]
    assert name == "round-obstacle.json"
    assert json.loads(content) == {
        k: v for k, v in json.loads(ROUND.read_text()).items() if k != "$schema"
    }


def test_the_panel_builds_fields_for_every_kind_of_object_in_2d_and_3d():
    import viser

    from sandbox.ui.authorpanel import AuthorPanel
    from tests.browser_util import free_port

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        sent: list[c.Command] = []
        panel = AuthorPanel(server.gui, server.scene, sent.append)
        for path in (ESCAPE, ROOT / "scenarios" / "ch2_escape_3d.json"):
            s = state(path)
            panel.sync(s)
            assert panel.what.options == (
                ("circle", "rectangle", "polygon", "robot", "target")
                if s.dim == 2
                else ("sphere", "box", "robot", "target")
            )
            labels = list(panel.object.options)
            assert labels[0] == "—" and len(labels) == 1 + sum(
                len(s.document.data.get(k, [])) for k in ("obstacles", "targets", "robots")
            )
            for kind in ("obstacles", "targets", "robots"):
                for i in range(len(s.document.data.get(kind, []))):
                    s.apply(e.Select(kind, i))
                    panel.sync(s)
                    assert panel._fields, (kind, i)
                    assert panel._marked_name is not None
            s.apply(e.Select("robots", 0))
            panel.sync(s)
            start, _ = panel._fields["start.position"]
            assert np.allclose(start.value, s.document.data["robots"][0]["start"]["position"])
            s.apply(e.Arm("polygon" if s.dim == 2 else "box"))
            panel.sync(s)
            assert panel.arm.label == "Cancel placing"
    finally:
        server.stop()


def test_in_3d_a_click_places_a_sphere_on_the_mid_plane_and_clicks_off_the_scene_are_refused():
    s = state(ROOT / "scenarios" / "ch2_escape_3d.json")
    n = len(s.setup.world.obstacles)
    s.apply(e.Arm("sphere"))
    s.apply(e.SceneClick((25.0, 5.0, 60.0), (0.0, 0.5, -1.0)))  # meets z = 22.5 at y = 23.75
    sphere = s.document.data["obstacles"][-1]
    assert sphere["shape"] == "sphere" and sphere["center"] == [25.0, 23.75, 22.5]
    assert len(s.setup.world.obstacles) == n + 1
    s.apply(e.Arm("box"))
    s.apply(e.SceneClick((25.0, 5.0, 60.0), (0.0, 0.0, 1.0)))  # upwards: misses the plane
    s.apply(e.SceneClick((100.0, 5.0, 60.0), (0.0, 0.0, -1.0)))  # outside the bounds
    assert len(s.setup.world.obstacles) == n + 1 and s.document.armed == "box"
    assert s.notices[-1].title == "Click inside the scene"


def test_a_waypoint_motion_dragged_saved_and_undone(tmp_path: Path):
    work = tmp_path / "work"
    s = state(ROUND, workdir=work)
    doc = s.document
    s.apply(e.SetMotion("obstacles", 0, "waypoints"))
    motion = doc.data["obstacles"][0]["motion"]
    assert motion == {"kind": "waypoints", "points": [[13.0, 8.5], [13.0, 11.5]],
                      "speed": 0.1, "loop": True}  # fmt: skip
    assert not s.setup.world.static and not s.notices
    # Mid-drag: only the drawn path follows; the end of the drag is the edit.
    s.apply(e.MoveWaypoint("obstacles", 0, 1, (15.0, 12.0)))
    assert doc.dragged == ("obstacles", 0, 1, (15.0, 12.0))
    assert doc.data["obstacles"][0]["motion"]["points"][1] == [13.0, 11.5]
    s.apply(e.MoveWaypoint("obstacles", 0, 1, (16.0, 12.5), final=True))
    assert doc.dragged is None
    assert doc.data["obstacles"][0]["motion"]["points"] == [[13.0, 8.5], [16.0, 12.5]]
    # The running world follows: 30 s + 50 s at 0.1 m/s reach the dragged point at 80 s.
    obstacle = s.setup.world.obstacles[0]
    assert np.allclose(obstacle.motion.at(80.0, obstacle.shape.reference).position, (16, 12.5))
    s.apply(e.MoveWaypoint("obstacles", 0, 0, (30.0, -4.0), final=True))  # clamped to bounds
    assert doc.data["obstacles"][0]["motion"]["points"][0] == [20.0, 0.0]
    s.apply(e.AddWaypoint("obstacles", 0))
    assert doc.data["obstacles"][0]["motion"]["points"][-1] == [13.0, 12.5]  # 3 m along -x
    s.apply(e.SetFields("obstacles", 0, (("motion.speed", 0.25), ("motion.loop", False))))
    s.apply(e.Save("moving"))
    saved = json.loads((work / "moving.json").read_text())
    assert saved["obstacles"][0]["motion"] == {
        "kind": "waypoints", "points": [[20.0, 0.0], [16.0, 12.5], [13.0, 12.5]],
        "speed": 0.25, "loop": False,
    }  # fmt: skip
    assert load_scenario(work / "moving.json").obstacles[0].motion.kind == "waypoints"

    def points() -> list[list[float]]:
        return doc.data["obstacles"][0]["motion"]["points"]

    s.apply(e.Undo())  # speed and loop
    assert doc.data["obstacles"][0]["motion"]["speed"] == 0.1 and len(points()) == 3
    s.apply(e.Undo())  # the added waypoint
    assert points() == [[20.0, 0.0], [16.0, 12.5]]
    s.apply(e.Undo())  # the clamped drag
    assert points() == [[13.0, 8.5], [16.0, 12.5]]
    s.apply(e.Undo())  # the first drag
    assert points() == [[13.0, 8.5], [13.0, 11.5]]
    s.apply(e.Undo())
    assert "motion" not in doc.data["obstacles"][0] and s.setup.world.static


def test_motion_edits_that_make_the_scenario_invalid_are_refused():
    s = state(ROUND)
    doc = s.document
    s.apply(e.SetMotion("obstacles", 0, "samples"))
    motion = doc.data["obstacles"][0]["motion"]
    assert motion["times"] == [0.0, 10.0, 20.0] and motion["points"][0] == [10.0, 8.5]
    before = doc.data
    # Sample 0 is where the obstacle is at t = 0: on the robot's start it is refused.
    s.apply(e.MoveWaypoint("obstacles", 0, 0, (2.0, 3.0), final=True))
    assert s.notices[-1].body.startswith(
        "robots[0].start.position: robot r1 starts inside or touching obstacle c1"
    )
    assert doc.data is before and doc.dragged is None
    assert np.allclose(s.setup.world.obstacles[0].motion.at(0.0, None).position, (10.0, 8.5))
    s.apply(e.SetMotion("targets", 0, "waypoints"))
    s.apply(e.SetFields("targets", 0, (("motion.speed", -1.0),)))
    assert s.notices[-1].body == "targets[0].motion.speed: must be >= 0"
    assert doc.data["targets"][0]["motion"]["speed"] == 0.1
    s.apply(e.SetMotion("targets", 0, "sine"))
    s.apply(e.SetFields("targets", 0, (("motion.direction", [0.0, 0.0]),)))
    assert s.notices[-1].body == "targets[0].motion.direction: must be a non-zero vector"
    s.apply(e.SetMotion("targets", 0, "constant_velocity"))
    assert doc.data["targets"][0]["motion"] == {"kind": "constant_velocity", "velocity": [0.1, 0.0]}
    assert np.allclose(s.setup.world.targets["goal"].at(10.0).position, (19.0, 13.5))
    s.apply(e.SetMotion("targets", 0, "static"))
    assert "motion" not in doc.data["targets"][0]


def test_a_robots_other_start_fields():
    s = state(ROUND)
    doc = s.document
    s.apply(e.SetFields("robots", 0, (("start.velocity", [0.5, -0.25]),)))
    assert np.allclose(s.setup.robots[0].x0, (2.0, 3.0, 0.5, -0.25)) and s.sim.t == 0.0
    s.apply(e.SetRobotModel(0, "unicycle"))
    assert doc.data["robots"][0]["start"] == {"position": [2, 3]}  # no velocity for it
    s.apply(e.SetFields("robots", 0, (("start.heading", 1.25),)))
    s.apply(e.SetFields("robots", 0, (("start.speed", 0.5),)))
    assert doc.data["robots"][0]["start"] == {"position": [2, 3], "heading": 1.25, "speed": 0.5}
    assert np.allclose(s.setup.robots[0].x0[:3], (2.0, 3.0, 1.25))
    s.apply(e.SetRobotModel(0, "dynamic_unicycle"))
    s.apply(e.SetFields("robots", 0, (("start.speed", 0.0),)))
    assert s.notices[-1].body.startswith("robots[0].start.speed:")
    assert doc.data["robots"][0]["start"]["speed"] == 0.5
    s.apply(e.Undo())
    s.apply(e.Undo())
    assert doc.data["robots"][0]["start"] == {"position": [2, 3], "heading": 1.25}


def test_the_panel_shows_motion_and_start_fields_and_waypoint_handles_that_drag():
    import viser

    from sandbox.ui.authorpanel import AuthorPanel
    from sandbox.ui.waypoints import waypoint_command
    from tests.browser_util import free_port

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        panel = AuthorPanel(server.gui, server.scene, lambda _: None)
        s = state(ROUND)
        s.apply(e.Select("obstacles", 0))
        panel.sync(s)
        assert panel._fields["motion.kind"][0].value == "static"
        assert panel.waypoints.handles == [] and len(panel.waypoints.path) == 0
        s.apply(e.SetMotion("obstacles", 0, "waypoints"))
        panel.sync(s)
        assert {"motion.speed", "motion.loop"} <= set(panel._fields)
        handles = panel.waypoints.handles
        assert [tuple(h.position[:2]) for h in handles] == [(13.0, 8.5), (13.0, 11.5)]
        path = [[10, 8.5], [13, 8.5], [13, 11.5], [10, 8.5]]  # p0, the waypoints, loop
        assert np.allclose(panel.waypoints.path[:, :2], path)
        h = handles[1]
        h.position = (15.0, 12.0, float(h.position[2]))  # the browser moved it
        for phase in ("start", "update", "end"):
            cmd = waypoint_command(viser.TransformControlsEvent(None, None, h, phase),
                                   "obstacles", 0, 1)  # fmt: skip
            if cmd is not None:
                s.apply(cmd)
            panel.sync(s)
            if phase == "update":  # the path follows the handle, which stays the same
                assert panel.waypoints.handles[1] is h
                assert np.allclose(panel.waypoints.path[2, :2], (15.0, 12.0))
                assert s.document.data["obstacles"][0]["motion"]["points"][1] == [13.0, 11.5]
        assert s.document.data["obstacles"][0]["motion"]["points"][1] == [15.0, 12.0]
        s.apply(e.Undo())
        panel.sync(s)
        assert tuple(panel.waypoints.handles[1].position[:2]) == (13.0, 11.5)
        s.apply(e.SetMotion("obstacles", 0, "samples"))
        panel.sync(s)
        times, _ = panel._fields["motion.times"]
        assert times.value == "0, 10, 20" and len(panel.waypoints.handles) == 3
        times.value = "0, 10, 5"  # typed: refused, and the text stays to be fixed
        s.apply(e.SetFields("obstacles", 0, (("motion.times", [0.0, 10.0, 5.0]),)))
        panel.sync(s)
        assert (
            s.notices[-1].body == "obstacles[0].motion.times[2]: times must be strictly increasing"
        )
        assert times.value == "0, 10, 5"
        s.apply(e.SetFields("obstacles", 0, (("motion.times", [0.0, 5.0, 20.0]),)))
        panel.sync(s)
        assert times.value == "0, 5, 20"
        s.apply(e.SetMotion("obstacles", 0, "sine"))
        panel.sync(s)
        assert panel.waypoints.handles == [] and len(panel.waypoints.path) == 240
        assert {"motion.direction", "motion.amplitude", "motion.wavenumber"} <= set(panel._fields)
        s.apply(e.Select("robots", 0))
        panel.sync(s)
        assert "start.velocity" in panel._fields and len(panel.waypoints.path) == 0
        s.apply(e.SetRobotModel(0, "unicycle"))
        s.apply(e.SetFields("robots", 0, (("start.heading", 0.5),)))
        panel.sync(s)
        assert "start.velocity" not in panel._fields
        assert panel._fields["start.heading"][0].value == pytest.approx(28.647890, abs=1e-5)
    finally:
        server.stop()


def test_resize_and_rotate_handles_are_validated_undoable_edits():
    s = state()
    doc = s.document
    # twin_n (circle, r = 2 at (15.848, 35.016)): its radius handle, in its local frame.
    s.apply(e.Reshape(2, "radius", (2.5, 1.0), (18.3, 36.0, 0.1)))  # mid-drag: a ghost only
    assert doc.data["obstacles"][2]["radius"] == 2.0
    assert doc.dragged == ("obstacles", 2, "radius", (18.3, 36.0, 0.1))
    s.apply(e.Reshape(2, "radius", (3.0, 4.0), (0.0, 0.0, 0.0), final=True))
    assert (
        doc.data["obstacles"][2]["radius"] == 5.0 and s.setup.world.obstacles[2].shape.radius == 5
    )
    s.apply(e.Reshape(2, "radius", (8.5, 0.0), (0.0, 0.0, 0.0), final=True))  # over r3's start
    assert s.notices[-1].body.startswith(
        "robots[2].start.position: robot r3 starts inside or touching obstacle twin_n"
    )
    assert doc.data["obstacles"][2]["radius"] == 5.0 and doc.dragged is None
    # wall (rectangle 10 × 1.2 at (25.5, 13)): rotate a quarter turn, then its corner.
    s.apply(e.Reshape(1, "rotate", (-7.0, 0.0), (0.0, 0.0, 0.0), final=True))  # from +y
    assert doc.data["obstacles"][1]["angle"] == pytest.approx(np.pi / 2, abs=1e-6)
    s.apply(e.Reshape(1, "corner", (-1.0, 4.0), (0.0, 0.0, 0.0), final=True))
    assert doc.data["obstacles"][1]["size"] == [8.0, 2.0]  # 2·|R(-θ)·p| in its own axes
    # cup (polygon): half a turn about its centroid mirrors every vertex through it.
    before = np.asarray(doc.data["obstacles"][0]["vertices"])
    centroid = np.asarray(s.setup.world.obstacles[0].shape.reference)
    s.apply(e.Reshape(0, "rotate", (0.0, -6.0), (0.0, 0.0, 0.0), final=True))
    after = np.asarray(doc.data["obstacles"][0]["vertices"])
    assert np.allclose(after, 2 * centroid - before, atol=2e-4)
    assert np.allclose(s.setup.world.obstacles[0].shape.reference, centroid, atol=2e-4)
    for _ in range(4):
        s.apply(e.Undo())
    assert doc.data == json.loads(ESCAPE.read_text()) and not doc.history.can_undo


def test_the_panel_draws_the_shape_handles_and_a_drag_of_one_reshapes():
    from types import SimpleNamespace

    import viser

    from sandbox.ui.authorpanel import AuthorPanel
    from sandbox.ui.shapehandles import shape_drag_command
    from tests.browser_util import free_port

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        panel = AuthorPanel(server.gui, server.scene, lambda _: None)
        s = state()
        s.apply(e.Select("obstacles", 2))
        panel.sync(s)
        assert list(panel.shapes.points) == ["radius"]
        assert np.allclose(panel.shapes.points["radius"], (2**0.5, -(2**0.5)))
        s.apply(e.Select("obstacles", 1))
        panel.sync(s)
        assert np.allclose(panel.shapes.points["corner"], (5.0, 0.6))
        assert np.allclose(panel.shapes.points["rotate"], (0.0, 0.6 + 2.5 * 0.012 * 45))
        # The pointer travels (-2, +1) from the grab: the corner goes to (3, 1.6).
        for phase in ("start", "update", "end"):
            event = SimpleNamespace(phase=phase, start_position=(30.5, 13.6, 0.7),
                                    end_position=(28.5, 14.6, 0.7))  # fmt: skip
            cmd = shape_drag_command(event, panel.shapes.points["corner"], 1, "corner")  # type: ignore[arg-type]
            if cmd is not None:
                s.apply(cmd)
            panel.sync(s)
        assert s.document.data["obstacles"][1]["size"] == [6.0, 3.2]
        assert np.allclose(panel.shapes.points["corner"], (3.0, 1.6))  # redrawn
        s.apply(e.Reshape(1, "corner", (0.0, 1.0), (0.0, 0.0, 0.0), final=True))
        assert s.notices[-1].body == "obstacles[1].size[0]: must be > 0"
        s.apply(e.Select("robots", 0))
        panel.sync(s)
        assert panel.shapes.points == {}
    finally:
        server.stop()
