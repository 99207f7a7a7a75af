"""IR-SIM interoperability (issue #13, item 6): export to IR-SIM's world YAML and back."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml

from sandbox.cli.main import main
from sandbox.export.irsim import CUSTOM_KEY, POINT_RADIUS, dump_yaml, to_irsim
from sandbox.export.irsim_import import IrsimError, from_irsim, load_yaml
from sandbox.scenario import load_scenario, validate_scenario
from sandbox.scenario.catalog import builtin_dir, scenario_files

TWO_D = [p for p in sorted(builtin_dir().glob("*.json")) if load_scenario(p).dimension == 2]


def _shape(ob) -> shapely.Geometry:
    """The obstacle's region at t = 0, for comparing shapes numerically."""
    if ob.shape == "circle":
        return shapely.Point(ob.center).buffer(ob.radius, 256)
    if ob.shape == "rectangle":
        w, h = ob.size
        box = shapely.box(-w / 2, -h / 2, w / 2, h / 2)
        c, s = math.cos(ob.angle), math.sin(ob.angle)
        return shapely.affinity.affine_transform(box, [c, -s, s, c, *ob.center])
    return shapely.Polygon(ob.vertices)


def _assert_same_world(a, b, point: float = 0.0) -> None:
    """Obstacles, robots and goals of scenarios ``a`` and ``b`` agree to 1e-12.

    ``point``: the radius ``a`` may give a point robot of ``b``.
    """
    assert a.bounds.min == pytest.approx(b.bounds.min, abs=1e-12)
    assert a.bounds.max == pytest.approx(b.bounds.max, abs=1e-12)
    assert a.sim.dt == b.sim.dt and a.sim.goal_tolerance == b.sim.goal_tolerance
    assert [o.id for o in a.obstacles] == [o.id for o in b.obstacles]
    for oa, ob in zip(a.obstacles, b.obstacles, strict=True):
        assert oa.shape == ob.shape
        ga, gb = _shape(oa), _shape(ob)
        assert ga.symmetric_difference(gb).area <= 1e-9 * max(ga.area, 1.0)
    assert [r.id for r in a.robots] == [r.id for r in b.robots]
    for ra, rb in zip(a.robots, b.robots, strict=True):
        assert ra.model.radius == (rb.model.radius or point or 0.0)
        assert ra.model.max_speed == rb.model.max_speed
        assert np.allclose(ra.start.position, rb.start.position, atol=1e-12)
        if hasattr(rb.start, "heading"):
            assert ra.start.heading == pytest.approx(rb.start.heading, abs=1e-12)
            assert ra.start.speed == pytest.approx(rb.start.speed, abs=1e-12)
        else:
            assert np.allclose(ra.start.velocity, rb.start.velocity, atol=1e-12)
        goal_a = a.target(ra.target).position
        goal_b = b.target(rb.target).position
        assert np.allclose(goal_a, goal_b, atol=1e-12)


def test_the_export_is_irsim_world_yaml() -> None:
    scenario = load_scenario(builtin_dir() / "ch2_escape_2d.json")
    doc = yaml.safe_load(dump_yaml(to_irsim(scenario), "a header"))
    assert set(doc) == {"world", "robot", "obstacle", "custom"}
    w = doc["world"]
    assert (w["width"], w["height"], w["offset"], w["step_time"]) == (45.0, 45.0, [0.0, 0.0], 0.01)
    r1 = doc["robot"][0]
    assert r1["name"] == "r1" and r1["kinematics"] == {"name": "omni"}
    assert r1["shape"] == {"name": "circle", "radius": 0.5}
    assert r1["state"] == [1.0, 1.0, 0.0] and r1["goal"] == [27.5, 28.0, 0.0]
    assert r1["vel_max"] == [2.0, 2.0]
    by_name = {o["name"]: o for o in doc["obstacle"]}
    assert by_name["wall"]["shape"] == {"name": "rectangle", "length": 10.0, "width": 1.2}
    assert by_name["wall"]["state"] == [25.5, 13.0, 0.0]
    cup = by_name["cup"]
    assert cup["shape"]["name"] == "polygon" and cup["state"] == [0.0, 0.0, 0.0]
    assert cup["shape"]["vertices"][0] == [11.8969, 7.8196]
    assert by_name["twin_n"]["shape"] == {"name": "circle", "radius": 2.0}
    assert doc["custom"][CUSTOM_KEY]["robots"]["r1"]["controller"]["kind"] == "switching"
    assert r1["behavior"] == {"name": "dash"} and "name" not in w  # IR-SIM names the world


def test_a_point_robot_is_a_small_disc_in_irsim_and_a_point_again_on_import() -> None:
    scenario = load_scenario(builtin_dir() / "ch2_example1_saddle.json")
    assert scenario.robots[0].model.radius == 0.0
    doc = to_irsim(scenario)
    assert doc["robot"][0]["shape"] == {"name": "circle", "radius": POINT_RADIUS}
    assert validate_scenario(from_irsim(doc)[0]).robots[0].model.radius == 0.0


def test_a_unicycle_exports_as_diff_with_heading_and_turn_rate() -> None:
    scenario = load_scenario(builtin_dir() / "ch5_fig5_5_detour.json")
    (robot,) = to_irsim(scenario)["robot"]
    assert robot["kinematics"] == {"name": "diff"}
    assert robot["state"] == [0.0, 0.0, 0.0] and robot["velocity"] == [0.2, 0.0]
    assert robot["vel_max"] == [0.2, 6.0] and robot["shape"]["radius"] == 1.0


@pytest.mark.parametrize("path", TWO_D, ids=lambda p: p.stem)
def test_round_trip_of_every_2d_scenario(path: Path) -> None:
    """Export, import, validate: the same obstacles, robots and goals; with the custom
    section the very same scenario, without it (a plain IR-SIM file) the same world."""
    scenario = load_scenario(path)
    doc = load_yaml(dump_yaml(to_irsim(scenario)))
    data, notes = from_irsim(doc)
    back = validate_scenario(data)
    assert notes == []
    _assert_same_world(back, scenario)
    assert back.to_json_data() == {
        k: v for k, v in scenario.to_json_data().items() if k != "$schema"
    }
    doc.pop("custom")
    bare = validate_scenario(from_irsim(doc, path.stem)[0])
    _assert_same_world(bare, scenario, point=POINT_RADIUS)
    assert all(r.controller.kind in ("switching", "polar") for r in bare.robots)


def test_a_hand_written_irsim_world_maps_its_subset() -> None:
    text = """
world: {width: 12, height: 8, offset: [-1, -2], step_time: 0.05}
robot:
  - kinematics: {name: diff}
    shape: {name: rectangle, length: 0.6, width: 0.8}
    state: [1, 1, 0.5]
    goal: [[[5, 5, 0], [9, 4, 0]]]  # one robot, two goals in a row
    vel_max: [1.5, 2.0]
    behavior: {name: dash}
  - number: 2
    name: [a, b]
    kinematics: {name: omni}
    shape: {name: circle, radius: 0.25}
    state: [[0, 4, 1.5707963267948966], [0, 5, 0]]
    velocity: [[1, 0], [0, 0]]
    goal: [[10, 4, 0], [10, 5, 0]]
obstacle:
  - number: 3
    distribution: {name: random}
    shape: {name: circle, radius: 1}
  - shape: {name: circle, radius: 0.5, center: [1, 0]}
    state: [3, 3, 1.5707963267948966]
  - shape: {name: rectangle, length: 2, width: 1}
    state: [6, 1, 0.3]
  - shape: {name: polygon, vertices: [[0, 0], [1, 0], [0, 1]]}
    state: [7, 3, 3.141592653589793]
  - shape: {name: linestring, vertices: [[0, 0], [1, 1]]}
"""
    data, notes = from_irsim(load_yaml(text), "hand")
    scenario = validate_scenario(data)
    assert scenario.name == "hand" and scenario.sim.dt == 0.05
    assert scenario.bounds.min == (-1.0, -2.0) and scenario.bounds.max == (11.0, 6.0)
    r0, a, b = scenario.robots
    assert r0.model.kind == "unicycle" and r0.controller.kind == "polar"
    assert r0.model.radius == pytest.approx(0.5)  # the 0.6 × 0.8 rectangle's circumcircle
    assert (r0.model.max_speed, r0.model.max_turn_rate) == (1.5, 2.0)
    assert r0.start.heading == 0.5 and scenario.target(r0.target).position == (9.0, 4.0)
    assert (a.id, b.id) == ("a", "b") and a.model.kind == "double_integrator"
    assert np.allclose(a.start.velocity, [0.0, 1.0], atol=1e-15)  # body frame turned by θ
    assert scenario.target(b.target).position == (10.0, 5.0)
    circle, rect, tri = scenario.obstacles
    assert np.allclose(circle.center, [3.0, 4.0], atol=1e-12) and circle.radius == 0.5
    assert rect.center == (6.0, 1.0) and rect.size == (2.0, 1.0) and rect.angle == 0.3
    assert np.allclose(tri.vertices, [[7, 3], [6, 3], [7, 2]], atol=1e-12)
    joined = "\n".join(notes)
    for expected in ("random", "linestring", "disc of radius 0.5", "2 goals", "'dash'"):
        assert expected in joined
    assert len(notes) == 5


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("robot: 3", "robot: expected a list of objects"),
        ("robot: [{state: [1, x]}]", "robot[0].state[1]: expected a finite number"),
        ("world: {width: -1}", "world.width: expected a number > 0"),
        ("obstacle: [{shape: {name: circle, radius: 0}}]", "obstacle[0].shape.radius"),
        ("robot: [{name: a}, {name: a}]", "robot[1].name: duplicate name 'a'"),
        ("world: [1, 2", "line 1"),
        ("- 1", "$: expected an IR-SIM world"),
    ],
)
def test_a_document_that_is_no_irsim_world_names_the_yaml_path(text: str, fault: str) -> None:
    with pytest.raises(IrsimError) as err:
        from_irsim(load_yaml(text))
    assert any(fault in f for f in err.value.faults), err.value.faults


def test_cli_export_and_import(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["export", "round_obstacle", "--irsim", "world.yaml"]) == 0
    assert "1 robots, 1 obstacles" in capsys.readouterr().out
    assert yaml.safe_load(Path("world.yaml").read_text())["obstacle"][0]["state"] == [
        10.0,
        8.5,
        0.0,
    ]
    assert main(["import-irsim", "world.yaml", "--out", "back.json"]) == 0
    capsys.readouterr()
    assert main(["validate", "back.json"]) == 0
    capsys.readouterr()
    original = load_scenario(builtin_dir() / "round_obstacle.json")
    _assert_same_world(load_scenario(Path("back.json")), original)
    assert main(["import-irsim", "world.yaml"]) == 0  # to stdout
    assert json.loads(capsys.readouterr().out)["name"] == "round-obstacle"


def test_cli_refusals_exit_2(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["export", "ch2_escape_3d", "--irsim", "w.yaml"]) == 2
    assert "IR-SIM is 2-D" in capsys.readouterr().err and not Path("w.yaml").exists()
    assert main(["export", "round_obstacle"]) == 2
    assert "--irsim" in capsys.readouterr().err
    assert main(["export", "round_obstacle", "--irsim", "w.json"]) == 2
    assert "--irsim must end in one of .yaml, .yml" in capsys.readouterr().err
    assert main(["import-irsim", "missing.yaml"]) == 2
    assert "missing.yaml: file not found" in capsys.readouterr().err
    Path("bad.yaml").write_text("robot: [{state: [1, nan]}]")
    assert main(["import-irsim", "bad.yaml"]) == 2
    assert "bad.yaml: robot[0].state[1]: expected a finite number" in capsys.readouterr().err
    # It parses, but the scenario it makes is invalid: the scenario's JSON path.
    Path("inside.yaml").write_text(
        "robot: [{state: [5, 5, 0], shape: {name: circle, radius: 0.2}}]\n"
        "obstacle: [{state: [5, 5, 0], shape: {name: circle, radius: 1}}]\n"
    )
    assert main(["import-irsim", "inside.yaml", "--out", "x.json"]) == 2
    err = capsys.readouterr().err
    assert "inside.yaml: imported scenario: robots[0]" in err and not Path("x.json").exists()


def test_every_listed_scenario_is_exportable_or_refused_with_a_reason(tmp_path: Path) -> None:
    for path in scenario_files():
        scenario = load_scenario(path)
        if scenario.dimension == 3:
            with pytest.raises(ValueError, match="2-D"):
                to_irsim(scenario)
        else:
            assert len(to_irsim(scenario)["robot"]) == len(scenario.robots)


@pytest.mark.parametrize("path", TWO_D, ids=lambda p: p.stem)
def test_irsim_itself_builds_the_exported_world(path: Path, tmp_path: Path) -> None:
    """IR-SIM (``ir-sim``, in the ``test`` extra) loads the export and places robots,
    goals and obstacles where the scenario has them.

    ``headless=True``: IR-SIM builds no figure, opens no window and listens to no
    keyboard, so this runs without a display (and ``env.end()`` does not wait).
    """
    import irsim  # a test dependency: missing, this fails rather than skips

    scenario = load_scenario(path)
    world = tmp_path / f"{path.stem}.yaml"
    world.write_text(dump_yaml(to_irsim(scenario)))
    env = irsim.make(str(world), headless=True)
    try:
        assert [r.name for r in env.robot_list] == [r.id for r in scenario.robots]
        for robot, mine in zip(env.robot_list, scenario.robots, strict=True):
            assert np.allclose(robot.state.ravel()[:2], mine.start.position, atol=1e-12)
            goal = np.asarray(robot.goal, dtype=float).ravel()[:2]
            assert np.allclose(goal, scenario.target(mine.target).position, atol=1e-12)
        assert len(env.obstacle_list) == len(scenario.obstacles)
        for theirs, ob in zip(env.obstacle_list, scenario.obstacles, strict=True):
            region = shapely.Polygon(np.asarray(theirs.vertices, dtype=float).T)
            ours = _shape(ob)
            # IR-SIM draws a circle as a polygon: compare within its chord error.
            assert region.symmetric_difference(ours).area <= 0.02 * ours.area
    finally:
        env.end()
