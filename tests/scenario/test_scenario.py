"""Scenario format v1: parsing, every fault with its JSON path, schema, world building."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sandbox.core import geometry
from sandbox.core.controllers import CONTROLLERS, ControllerSpec
from sandbox.core.robots.models import MODELS
from sandbox.core.world import World
from sandbox.scenario import (
    Scenario,
    ScenarioError,
    build_world,
    load_scenario,
    parse_scenario,
    scenario_schema,
    validate_scenario,
)
from sandbox.scenario import checks as checks_module
from sandbox.scenario.checks import check_document
from sandbox.scenario.faults import format_path

Doc = dict[str, Any]
BAD_DIR = Path(__file__).resolve().parents[1] / "data" / "bad"


def doc2() -> Doc:
    """A valid 2-D scenario touching every 2-D feature."""
    return {
        "version": 1,
        "name": "test-2d",
        "title": "Test",
        "dimension": 2,
        "bounds": {"min": [0, 0], "max": [45, 45]},
        "obstacles": [
            {"id": "c1", "shape": "circle", "center": [10, 10], "radius": 2},
            {"id": "r1", "shape": "rectangle", "center": [20, 30], "size": [8, 2], "angle": 0.3},
            {"id": "u1", "shape": "polygon", "vertices": [[30, 0], [34, 0], [34, 4]], "rf": 0.5},
            {
                "id": "m1",
                "shape": "circle",
                "center": [3, 8],
                "radius": 1,
                "motion": {
                    "kind": "waypoints",
                    "points": [[3, 8], [9, 8]],
                    "speed": 0.1,
                    "loop": True,
                },
            },
        ],
        "targets": [
            {"id": "goal", "position": [27.5, 28]},
            {
                "id": "leader",
                "position": [0, 0],
                "motion": {
                    "kind": "sine",
                    "direction": [1, 1],
                    "speed": 0.09,
                    "amplitude": 1.0,
                    "wavenumber": 0.15,
                },
            },
        ],
        "robots": [
            {
                "id": "r1",
                "model": {"kind": "double_integrator", "radius": 0.5, "max_accel": None},
                "start": {"position": [1, 1], "velocity": [0, 0]},
                "target": "goal",
                "controller": {"kind": "pfm"},
            },
            {
                "id": "r2",
                "model": {"kind": "unicycle"},
                "start": {"position": [5, 1], "heading": 1.0, "speed": 0.5},
                "target": "leader",
                "controller": {"kind": "pfm", "k1": 2.0},
            },
        ],
        "sim": {"dt": 0.01, "duration": 300.0, "goal_tolerance": 0.1, "seed": 0},
    }


def doc3() -> Doc:
    """A valid 3-D scenario."""
    return {
        "version": 1,
        "name": "test-3d",
        "dimension": 3,
        "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
        "obstacles": [
            {"id": "s1", "shape": "sphere", "center": [5, 5, 5], "radius": 1},
            {
                "id": "b1",
                "shape": "box",
                "center": [2, 7, 5],
                "size": [2, 2, 2],
                "motion": {"kind": "constant_velocity", "velocity": [0, 0, 0.1]},
            },
        ],
        "targets": [
            {
                "id": "goal",
                "position": [9, 9, 9],
                "motion": {"kind": "samples", "times": [0, 10], "points": [[9, 9, 9], [8, 8, 8]]},
            }
        ],
        "robots": [
            {
                "id": "r1",
                "model": {"kind": "double_integrator"},
                "start": {"position": [1, 1, 1]},
                "target": "goal",
                "controller": {"kind": "pfm"},
            }
        ],
    }


def faults_of(data: Any) -> list[str]:
    """The faults of ``data`` (serialised to JSON and parsed); fails if it is valid."""
    with pytest.raises(ScenarioError) as info:
        parse_scenario(json.dumps(data))
    assert all(isinstance(f, str) for f in info.value.faults)
    return info.value.faults


def assert_fault(faults: list[str], expected: str) -> None:
    assert any(expected in f for f in faults), f"{expected!r} not in {faults}"


# ------------------------------------------------------------------------- valid


def test_valid_2d_scenario_parses_with_defaults() -> None:
    s = parse_scenario(json.dumps(doc2()))
    assert s.dimension == 2 and s.name == "test-2d"
    assert [o.id for o in s.obstacles] == ["c1", "r1", "u1", "m1"]
    assert s.obstacles[0].motion.kind == "static"
    assert s.sim.dt == 0.01 and s.sim.goal_tolerance == 0.1 and s.sim.seed == 0
    r1, r2 = s.robots
    assert type(r1.model_params()) is MODELS["double_integrator"].params
    assert type(r1.start_state()) is MODELS["double_integrator"].start
    assert type(r1.controller_params()) is CONTROLLERS["pfm"].params
    assert r1.controller_params() == CONTROLLERS["pfm"].params()  # thesis defaults
    assert r2.start_state() == MODELS["unicycle"].start(position=(5, 1), heading=1.0, speed=0.5)
    assert r2.controller_params().k1 == 2.0  # type: ignore[attr-defined]
    assert s.target("leader").motion.kind == "sine"
    assert s.robot("r2").radius == 0.5


def test_minimal_scenario_needs_only_the_header() -> None:
    s = parse_scenario(
        '{"version": 1, "name": "x", "dimension": 2, "bounds": {"min": [0, 0], "max": [1, 1]}}'
    )
    assert s.obstacles == () and s.robots == () and s.sim.duration == 300.0


def test_valid_3d_scenario_parses_and_builds() -> None:
    s = parse_scenario(json.dumps(doc3()))
    world = build_world(s)
    assert isinstance(world, World) and world.dim == 3
    assert isinstance(world.obstacles[0].shape, geometry.Sphere)
    assert isinstance(world.obstacles[1].shape, geometry.Box)
    shapes, vel, _ = world.shapes_at(10.0)
    np.testing.assert_allclose(shapes[1].reference, [2, 7, 6])
    np.testing.assert_allclose(vel[1], [0, 0, 0.1])
    np.testing.assert_allclose(world.targets["goal"].at(5.0).position, [8.5, 8.5, 8.5])


def test_build_world_2d() -> None:
    world = build_world(parse_scenario(json.dumps(doc2())))
    kinds = [type(o.shape) for o in world.obstacles]
    assert kinds == [geometry.Circle, geometry.Rectangle, geometry.Polygon, geometry.Circle]
    poly = world.obstacles[2].shape
    assert isinstance(poly, geometry.Polygon) and poly.rf == 0.5
    np.testing.assert_allclose(world.bounds[1], [45, 45])
    # the moving circle follows its waypoints at 0.1 m/s
    shapes, vel, _ = world.shapes_at(10.0)
    np.testing.assert_allclose(shapes[3].reference, [4, 8])
    np.testing.assert_allclose(vel[3], [0.1, 0])
    # the sine target is (5.4.1)
    k = world.targets["leader"].at(100.0)
    s = 9.0
    u, n = np.array([1, 1]) / np.sqrt(2), np.array([1, -1]) / np.sqrt(2)
    np.testing.assert_allclose(k.position, s * u + np.sin(0.15 * s) * n)


def test_dollar_schema_key_is_accepted_and_round_trips() -> None:
    d = doc2()
    d["$schema"] = "./scenario.schema.json"
    s = parse_scenario(json.dumps(d))
    assert s.schema_uri == "./scenario.schema.json"
    again = validate_scenario(s.to_json_data())
    assert again == s
    assert again.to_json_data()["$schema"] == "./scenario.schema.json"


def test_null_speed_bound_survives_round_trip() -> None:
    d = doc2()
    d["robots"][0]["model"]["max_speed"] = None
    s = parse_scenario(json.dumps(d))
    assert validate_scenario(s.to_json_data()).robots[0].model_params().max_speed is None  # type: ignore[attr-defined]


def test_point_robot_radius_zero_is_fine() -> None:
    d = doc2()
    d["robots"][0]["model"]["radius"] = 0
    assert parse_scenario(json.dumps(d)).robots[0].radius == 0.0


def test_obstacle_and_robot_may_share_an_id() -> None:
    """Ids are unique per kind (the contract's own example has obstacle and robot r1)."""
    d = doc2()
    assert d["obstacles"][1]["id"] == d["robots"][0]["id"] == "r1"
    parse_scenario(json.dumps(d))


# ------------------------------------------------------------------------ faults

Mutation = Callable[[Doc], None]


def _set(path: str, value: Any) -> Mutation:
    """A mutation setting ``path`` (``a.b[0].c``) to ``value``."""

    def parts() -> Iterator[str | int]:
        for piece in path.replace("[", ".[").split("."):
            if piece.startswith("["):
                yield int(piece[1:-1])
            elif piece:
                yield piece

    def apply(d: Doc) -> None:
        *head, last = list(parts())
        node: Any = d
        for p in head:
            node = node[p]
        node[last] = value

    return apply


def _append(key: str, value: Any) -> Mutation:
    return lambda d: d[key].append(copy.deepcopy(value))


def _robot(**changes: Any) -> Mutation:
    def apply(d: Doc) -> None:
        d["robots"][0].update(changes)

    return apply


FAULTS: list[tuple[str, Mutation, str]] = [
    ("unknown top-level field", _set("colour", "red"), "colour: unknown field"),
    (
        "unknown obstacle field",
        _set("obstacles[0].colour", "red"),
        "obstacles[0].colour: unknown field",
    ),
    (
        "unknown motion field",
        _set("obstacles[3].motion.pace", 1),
        "obstacles[3].motion.pace: unknown field",
    ),
    (
        "unknown model field",
        _set("robots[0].model.wings", 2),
        "robots[0].model.wings: unknown field",
    ),
    ("unknown gain", _set("robots[0].controller.k9", 2), "robots[0].controller.k9: unknown field"),
    (
        "unknown start field",
        _set("robots[1].start.velocity", [0, 0]),
        "robots[1].start.velocity: unknown field",
    ),
    ("wrong version", _set("version", 2), "version: must be 1"),
    ("missing version", lambda d: d.pop("version"), "version: required"),
    ("missing radius", lambda d: d["obstacles"][0].pop("radius"), "obstacles[0].radius: required"),
    ("missing start", lambda d: d["robots"][0].pop("start"), "robots[0].start: required"),
    ("bad name", _set("name", "Bad Name"), "name: must match"),
    ("bad dimension", _set("dimension", 4), "dimension: must be 2 or 3"),
    ("wrong type", _set("obstacles[0].radius", "big"), "obstacles[0].radius: must be a number"),
    (
        "center length",
        _set("obstacles[0].center", [1, 2, 3]),
        "obstacles[0].center: expected 2 coordinates, got 3",
    ),
    (
        "vertex length",
        _set("obstacles[2].vertices[1]", [1]),
        "obstacles[2].vertices[1]: expected 2 coordinates, got 1",
    ),
    ("size length", _set("obstacles[1].size", [1]), "obstacles[1].size: expected 2 sizes, got 1"),
    (
        "target length",
        _set("targets[0].position", [1, 2, 3]),
        "targets[0].position: expected 2 coordinates",
    ),
    (
        "start length",
        _set("robots[0].start.position", [1]),
        "robots[0].start.position: expected 2 coordinates",
    ),
    (
        "velocity length",
        _set("robots[0].start.velocity", [0, 0, 0]),
        "robots[0].start.velocity: expected 2",
    ),
    (
        "waypoint length",
        _set("obstacles[3].motion.points[1]", [1, 2, 3]),
        "obstacles[3].motion.points[1]: expected 2",
    ),
    (
        "direction length",
        _set("targets[1].motion.direction", [1]),
        "targets[1].motion.direction: expected 2",
    ),
    ("bounds length", _set("bounds.min", [0, 0, 0]), "bounds.min: expected 2 coordinates"),
    (
        "3-D shape in 2-D",
        _append("obstacles", {"id": "s", "shape": "sphere", "center": [5, 5, 5], "radius": 1}),
        "obstacles[4].shape: a sphere is 3-D but the scenario is 2-D",
    ),
    ("bounds min >= max", _set("bounds.max", [45, 0]), "bounds.max[1]: must be > bounds.min[1]"),
    (
        "NaN",
        _set("obstacles[0].radius", float("nan")),
        "obstacles[0].radius: must be a finite number (got NaN)",
    ),
    (
        "Infinity",
        _set("robots[0].model.sensor_range", float("inf")),
        "robots[0].model.sensor_range: must be a finite number (got Infinity)",
    ),
    (
        "-Infinity",
        _set("obstacles[0].center[1]", float("-inf")),
        "obstacles[0].center[1]: must be a finite number (got -Infinity)",
    ),
    ("zero radius", _set("obstacles[0].radius", 0), "obstacles[0].radius: must be > 0"),
    ("negative size", _set("obstacles[1].size", [8, -2]), "obstacles[1].size[1]: must be > 0"),
    ("negative rf", _set("obstacles[2].rf", -1), "obstacles[2].rf: must be >= 0"),
    ("zero dt", _set("sim.dt", 0), "sim.dt: must be > 0"),
    ("negative duration", _set("sim.duration", -1), "sim.duration: must be > 0"),
    ("zero tolerance", _set("sim.goal_tolerance", 0), "sim.goal_tolerance: must be > 0"),
    ("fractional seed", _set("sim.seed", 1.5), "sim.seed: must be an integer"),
    (
        "negative robot radius",
        _set("robots[0].model.radius", -0.1),
        "robots[0].model.radius: must be >= 0",
    ),
    ("negative gain", _set("robots[0].controller.k1", -1), "robots[0].controller.k1: must be > 0"),
    (
        "self-intersecting polygon",
        _set("obstacles[2].vertices", [[30, 0], [34, 4], [34, 0], [30, 4]]),
        "obstacles[2].vertices: polygon is not simple",
    ),
    (
        "two-vertex polygon",
        _set("obstacles[2].vertices", [[30, 0], [34, 4]]),
        "obstacles[2].vertices: must have at least 3 items",
    ),
    (
        "duplicate obstacle id",
        _set("obstacles[1].id", "c1"),
        "obstacles[1].id: duplicate obstacle id 'c1'",
    ),
    (
        "duplicate target id",
        _set("targets[1].id", "goal"),
        "targets[1].id: duplicate target id 'goal'",
    ),
    ("duplicate robot id", _set("robots[1].id", "r1"), "robots[1].id: duplicate robot id 'r1'"),
    ("empty id", _set("obstacles[0].id", ""), "obstacles[0].id: must not be empty"),
    (
        "unknown target",
        _set("robots[0].target", "nowhere"),
        "robots[0].target: unknown target 'nowhere'",
    ),
    (
        "robot inside obstacle",
        _set("robots[0].start.position", [10, 10.5]),
        "robots[0].start.position: robot r1 starts inside or touching obstacle c1 (clearance -2 m)",
    ),
    (
        "robot touching obstacle",
        _set("robots[0].start.position", [12.5, 10]),
        "robots[0].start.position: robot r1 starts inside or touching obstacle c1 (clearance 0 m)",
    ),
    (
        "robot in rounded polygon",
        _set("robots[0].start.position", [33.5, 1]),
        "robots[0].start.position: robot r1 starts inside or touching obstacle u1",
    ),
    ("too many steps", _set("sim.dt", 1e-6), "sim.duration: duration/dt is 3e+08 steps"),
    (
        "dynamic unicycle at rest",
        _robot(model={"kind": "dynamic_unicycle"}, start={"position": [1, 1]}),
        "robots[0].start.speed: must be non-zero",
    ),
    (
        "unicycle heading type",
        _set("robots[1].start.heading", "north"),
        "robots[1].start.heading: must be a number",
    ),
    (
        "unknown shape",
        _set("obstacles[1].shape", "triangle"),
        "obstacles[1].shape: unknown shape 'triangle'; expected one of circle, rectangle, polygon, sphere, box",
    ),
    ("missing shape", lambda d: d["obstacles"][0].pop("shape"), "obstacles[0].shape: required"),
    (
        "unknown motion",
        _set("obstacles[3].motion.kind", "teleport"),
        "obstacles[3].motion.kind: unknown motion kind 'teleport'",
    ),
    (
        "unknown model",
        _set("robots[0].model.kind", "hovercraft"),
        "robots[0].model.kind: unknown robot model kind 'hovercraft'; expected one of double_integrator",
    ),
    (
        "unknown controller",
        _set("robots[0].controller.kind", "magic"),
        "robots[0].controller.kind: unknown controller kind 'magic'; expected one of pfm",
    ),
    ("obstacle not an object", _set("obstacles[0]", 3), "obstacles[0]: must be an object"),
    (
        "zero sine direction",
        _set("targets[1].motion.direction", [0, 0]),
        "targets[1].motion.direction: must be a non-zero vector",
    ),
    (
        "samples not increasing",
        _set(
            "targets[0].motion",
            {"kind": "samples", "times": [0, 2, 1], "points": [[1, 1], [2, 2], [3, 3]]},
        ),
        "targets[0].motion.times[2]: times must be strictly increasing",
    ),
    (
        "samples count",
        _set("targets[0].motion", {"kind": "samples", "times": [0, 1], "points": [[1, 1]]}),
        "targets[0].motion.points: expected 2 points",
    ),
    (
        "negative waypoint speed",
        _set("obstacles[3].motion.speed", -1),
        "obstacles[3].motion.speed: must be >= 0",
    ),
]


@pytest.mark.parametrize(
    ("mutate", "expected"), [f[1:] for f in FAULTS], ids=[f[0] for f in FAULTS]
)
def test_fault_is_reported_with_its_path(mutate: Mutation, expected: str) -> None:
    d = doc2()
    mutate(d)
    faults = faults_of(d)
    assert_fault(faults, expected)


def test_unicycle_in_3d_is_rejected_at_model_kind() -> None:
    d = doc3()
    d["robots"][0]["model"] = {"kind": "unicycle"}
    d["robots"][0]["start"] = {"position": [1, 1]}
    assert_fault(
        faults_of(d), "robots[0].model.kind: model 'unicycle' is 2-D only but the scenario is 3-D"
    )


def test_2d_shape_in_3d_suggests_the_3d_one() -> None:
    d = doc3()
    d["obstacles"].append({"id": "c", "shape": "circle", "center": [1, 1], "radius": 1})
    assert_fault(
        faults_of(d), "obstacles[2].shape: a circle is 2-D but the scenario is 3-D (use a sphere)"
    )


def test_box_size_length_in_3d() -> None:
    d = doc3()
    d["obstacles"][1]["size"] = [1, 1]
    assert_fault(faults_of(d), "obstacles[1].size: expected 3 sizes, got 2")


def test_robot_inside_moving_obstacle_uses_its_t0_position() -> None:
    d = doc2()
    d["obstacles"][0]["motion"] = {"kind": "samples", "times": [0, 1], "points": [[1, 1], [2, 2]]}
    faults = faults_of(d)
    assert_fault(faults, "robots[0].start.position: robot r1 starts inside or touching obstacle c1")


def test_many_faults_are_reported_together() -> None:
    d = doc2()
    d["colour"] = "blue"
    d["obstacles"][0]["radius"] = -1
    d["obstacles"][1]["id"] = "c1"
    d["obstacles"][2]["vertices"] = [[30, 0], [34, 4], [34, 0], [30, 4]]
    d["obstacles"][3]["center"] = [1, 2, 3]
    d["targets"][0]["position"] = [float("nan"), 1]
    d["robots"][0]["target"] = "nowhere"
    d["robots"][1]["controller"]["kind"] = "magic"
    d["sim"]["dt"] = 0
    faults = faults_of(d)
    for expected in (
        "colour: unknown field",
        "obstacles[0].radius: must be > 0",
        "obstacles[1].id: duplicate obstacle id",
        "obstacles[2].vertices: polygon is not simple",
        "obstacles[3].center: expected 2 coordinates, got 3",
        "targets[0].position[0]: must be a finite number",
        "robots[0].target: unknown target",
        "robots[1].controller.kind: unknown controller kind 'magic'",
        "sim.dt: must be > 0",
    ):
        assert_fault(faults, expected)
    assert len(faults) == len(set(faults)) == 9, faults


def test_several_robots_in_obstacles_are_all_reported() -> None:
    d = doc2()
    d["robots"][0]["start"]["position"] = [10, 10]
    d["robots"][1]["start"]["position"] = [20, 30]
    faults = faults_of(d)
    assert_fault(faults, "robots[0].start.position: robot r1 starts inside or touching obstacle c1")
    assert_fault(faults, "robots[1].start.position: robot r2 starts inside or touching obstacle r1")


def test_model_validate_reports_paths_too() -> None:
    d = doc2()
    d["obstacles"][0]["radius"] = 0
    with pytest.raises(Exception) as info:
        Scenario.model_validate(d)
    errors = info.value.errors()  # type: ignore[attr-defined]
    assert [format_path(e["loc"]) for e in errors] == ["obstacles[0].radius"]


# -------------------------------------------------------- controller compatibility


def test_every_registered_model_controller_pair_is_accepted_or_explained() -> None:
    for mkind, mspec in MODELS.items():
        for ckind, cspec in CONTROLLERS.items():
            for dim in sorted(mspec.dims):
                d = doc3() if dim == 3 else doc2()
                d["robots"] = d["robots"][:1]
                d["robots"][0]["model"] = {"kind": mkind}
                start: Doc = {"position": d["robots"][0]["start"]["position"]}
                if mkind != "double_integrator":
                    start["speed"] = 0.5
                d["robots"][0]["start"] = start
                d["robots"][0]["controller"] = {"kind": ckind}
                why = cspec.incompatibility(mkind, frozenset(mspec.accepts), dim)
                if why is None:
                    parse_scenario(json.dumps(d))
                else:
                    assert_fault(faults_of(d), f"robots[0].controller.kind: {why}")


def test_incompatible_controller_is_rejected_with_the_registry_reason(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    twist = ControllerSpec(
        kind="pfm",
        title="twist-only",
        chapter="-",
        params=CONTROLLERS["pfm"].params,
        output="twist",
        dims=frozenset({2}),
        stage_names=("a",),
        init=CONTROLLERS["pfm"].init,
        step=CONTROLLERS["pfm"].step,
    )
    monkeypatch.setattr(checks_module, "CONTROLLERS", {"pfm": twist})
    faults = [str(f) for f in check_document(doc2())]
    assert faults == [
        "robots[0].controller.kind: controller 'pfm' outputs twist commands, which the "
        "'double_integrator' model cannot execute"
    ]
    faults = [str(f) for f in check_document(doc3())]
    assert faults[0].startswith("robots[0].controller.kind: controller 'pfm' works in 2-D only")


# ------------------------------------------------------------------------ schema


def _consts(node: Any) -> Iterator[Any]:
    if isinstance(node, dict):
        if "const" in node:
            yield node["const"]
        for v in node.values():
            yield from _consts(v)
    elif isinstance(node, list):
        for v in node:
            yield from _consts(v)


def test_schema_lists_every_registered_kind() -> None:
    schema = scenario_schema()
    assert isinstance(schema, dict)
    json.dumps(schema)
    assert schema["$id"] and schema["title"]
    assert "$schema" in schema["properties"]
    consts = set(_consts(schema))
    assert set(CONTROLLERS) <= consts
    assert set(MODELS) <= consts
    assert {"circle", "rectangle", "polygon", "sphere", "box"} <= consts
    assert {"static", "constant_velocity", "waypoints", "sine", "samples"} <= consts
    assert schema["additionalProperties"] is False


def test_schema_keeps_registry_defaults_and_descriptions() -> None:
    defs = scenario_schema()["$defs"]
    pfm = defs["PfmController"]["properties"]
    assert pfm["k1"]["default"] == CONTROLLERS["pfm"].params().k1  # type: ignore[attr-defined]
    assert "description" in pfm["xi"]
    assert defs["DoubleIntegratorModel"]["properties"]["radius"]["minimum"] == 0


# ---------------------------------------------------------------- text and files


@pytest.mark.parametrize(
    ("literal", "shown"),
    [("NaN", "NaN"), ("Infinity", "Infinity"), ("-Infinity", "-Infinity"), ("1e999", "Infinity")],
)
def test_non_finite_literals_are_refused_with_their_path(literal: str, shown: str) -> None:
    text = json.dumps(doc2()).replace('"radius": 2', f'"radius": {literal}', 1)
    assert literal in text
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    assert info.value.faults == [f"obstacles[0].radius: must be a finite number (got {shown})"]


def test_malformed_json_gives_line_and_column() -> None:
    text = '{\n  "version": 1,\n  "name": "x"\n  "dimension": 2\n}'
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, source="bad.json")
    assert info.value.faults == ["line 4, column 3: Expecting ',' delimiter"]
    assert str(info.value) == "bad.json: line 4, column 3: Expecting ',' delimiter"


def test_duplicate_keys_are_refused() -> None:
    text = json.dumps(doc2()).replace('"radius": 2', '"radius": 2, "radius": 3', 1)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    assert info.value.faults == ["obstacles[0].radius: duplicate key"]


@pytest.mark.parametrize("text", ["[]", "3", '"scenario"', "null"])
def test_non_object_documents_are_refused(text: str) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    assert info.value.faults == ["$: must be an object"]


def test_deeply_nested_document_gives_a_fault_not_a_traceback() -> None:
    with pytest.raises(ScenarioError):
        parse_scenario('{"version": 1, "title": ' + "[" * 100_000 + "]" * 100_000 + "}")


def test_load_scenario_reads_files(tmp_path: Path) -> None:
    good = tmp_path / "good.json"
    good.write_text(json.dumps(doc2()), encoding="utf-8")
    assert load_scenario(good).name == "test-2d"
    assert load_scenario(str(good)).name == "test-2d"
    bom = tmp_path / "bom.json"
    bom.write_bytes(b"\xef\xbb\xbf" + json.dumps(doc3()).encode())
    assert load_scenario(bom).dimension == 3


def test_load_scenario_errors(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "missing.json")
    assert info.value.faults == ["file not found"]
    assert info.value.source.endswith("missing.json")
    latin = tmp_path / "latin1.json"
    latin.write_bytes('{"version": 1, "name": "caf\xe9"}'.encode("latin-1"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(latin)
    assert info.value.faults[0].startswith("not valid UTF-8")
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    assert "directory" in info.value.faults[0]


def test_every_bad_fixture_is_refused_with_its_expected_fault() -> None:
    files = sorted(BAD_DIR.glob("*.json"))
    assert files, "no fixtures"
    for path in files:
        expected = json.loads(path.with_suffix(".expected").read_text())
        with pytest.raises(ScenarioError) as info:
            load_scenario(path)
        for fault in expected:
            assert_fault(info.value.faults, fault)


# -------------------------------------------------------------------- robustness

_json = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**6), 10**6)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=6,
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


_PATHS = [p for p in _paths(doc2()) if p]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(index=st.integers(0, len(_PATHS) - 1), value=_json, drop=st.booleans())
def test_any_mutation_gives_a_scenario_or_faults_never_a_traceback(
    index: int, value: Any, drop: bool
) -> None:
    d = doc2()
    *head, last = _PATHS[index]
    node: Any = d
    for p in head:
        node = node[p]
    if drop and isinstance(node, dict):
        del node[last]
    else:
        node[last] = value
    try:
        parse_scenario(json.dumps(d))
    except ScenarioError as exc:
        assert exc.faults
        for fault in exc.faults:
            assert isinstance(fault, str) and ": " in fault
            assert "internal error" not in fault, fault
