"""Strict scenario types, bounded counts and linear-time fault collection (issue #15)."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sandbox.cli.main import main
from sandbox.scenario import ScenarioError, parse_scenario, scenario_schema, validate_scenario
from sandbox.scenario import faults as faults_module
from sandbox.scenario.limits import (
    MAX_COORD,
    MAX_ID_LENGTH,
    MAX_OBSTACLES,
    MAX_POLYGON_VERTICES,
    MAX_ROBOTS,
    MAX_TOTAL_VERTICES,
)
from sandbox.scenario.load import MAX_REPORTED_FAULTS

ROOT = Path(__file__).resolve().parents[2]
ROUND: dict[str, Any] = json.loads((ROOT / "scenarios" / "round_obstacle.json").read_text())


def faults_of(mutate: Callable[[dict[str, Any]], object]) -> list[str]:
    """The fault lines of ``round_obstacle.json`` after ``mutate``."""
    doc = copy.deepcopy(ROUND)
    mutate(doc)
    with pytest.raises(ScenarioError) as err:
        parse_scenario(json.dumps(doc))
    return err.value.faults


def obstacle(doc: dict[str, Any]) -> dict[str, Any]:
    return doc["obstacles"][0]


@pytest.mark.parametrize(
    "mutate, fault",
    [
        (
            lambda d: obstacle(d).__setitem__("radius", "2.5"),
            "obstacles[0].radius: must be a number, not the string '2.5'",
        ),
        (
            lambda d: obstacle(d).__setitem__("radius", True),
            "obstacles[0].radius: must be a number, not the boolean true",
        ),
        (
            lambda d: obstacle(d).__setitem__("center", [1, "2"]),
            "obstacles[0].center[1]: must be a number, not the string '2'",
        ),
        (
            lambda d: d["robots"][0]["controller"].__setitem__("k1", False),
            "robots[0].controller.k1: must be a number, not the boolean false",
        ),
        (
            lambda d: d["robots"][0]["model"].__setitem__("radius", "0.5"),
            "robots[0].model.radius: must be a number, not the string '0.5'",
        ),
        (
            lambda d: d["sim"].__setitem__("seed", True),
            "sim.seed: must be an integer, not the boolean true",
        ),
        (
            lambda d: d["robots"][0]["start"].__setitem__("velocity", [0, "0"]),
            "robots[0].start.velocity[1]: must be a number, not the string '0'",
        ),
    ],
)
def test_strings_and_booleans_are_not_numbers(mutate: Callable[..., object], fault: str) -> None:
    assert faults_of(mutate) == [fault]


def test_integers_are_numbers() -> None:
    doc = copy.deepcopy(ROUND)
    obstacle(doc)["radius"] = 2
    obstacle(doc)["center"] = [10, 8]
    scenario = validate_scenario(doc)
    assert scenario.obstacles[0].radius == 2.0  # type: ignore[union-attr]


def test_ids_are_short_printable_names() -> None:
    long_id = "x" * 1_000_000
    assert faults_of(lambda d: obstacle(d).__setitem__("id", long_id)) == [
        f"obstacles[0].id: must have at most {MAX_ID_LENGTH} characters (got 1000000)"
    ]
    assert faults_of(lambda d: d["robots"][0].__setitem__("id", "r\n1")) == [
        "robots[0].id: must be printable: no control characters, tabs or line breaks"
    ]
    assert faults_of(lambda d: d.__setitem__("name", "n" * 65)) == [
        "name: must have at most 64 characters (got 65)"
    ]


def test_coordinates_are_bounded() -> None:
    assert faults_of(lambda d: obstacle(d).__setitem__("center", [1e308, 5])) == [
        f"obstacles[0].center[0]: must be within ±{MAX_COORD:g} (got 1e+308)"
    ]
    assert faults_of(lambda d: obstacle(d).__setitem__("radius", 2e6)) == [
        "obstacles[0].radius: must be at most 1e+06 (got 2e+06)"
    ]
    assert faults_of(lambda d: d["robots"][0]["start"].__setitem__("velocity", [1e300, 1e300])) == [
        "robots[0].start.velocity[0]: must be within ±1e+06 (got 1e+300)",
        "robots[0].start.velocity[1]: must be within ±1e+06 (got 1e+300)",
    ]
    faults = faults_of(lambda d: d["bounds"].__setitem__("max", [2e6, 16]))
    assert faults == ["bounds.max[0]: must be within ±1e+06 (got 2e+06)"]


def test_a_start_speed_above_max_speed_is_refused() -> None:
    assert faults_of(lambda d: d["robots"][0]["start"].__setitem__("velocity", [3, 0])) == [
        "robots[0].start.velocity: start speed 3 m/s is above the model's max_speed 2 m/s"
    ]

    def unicycle(d: dict[str, Any]) -> None:
        d["robots"][0]["model"] = {"kind": "unicycle", "max_speed": 1.0}
        d["robots"][0]["start"] = {"position": [2, 3], "heading": 0.0, "speed": -1.5}

    assert faults_of(unicycle) == [
        "robots[0].start.speed: start speed 1.5 m/s is above the model's max_speed 1 m/s"
    ]


def circle(i: int, radius: float = 0.1) -> dict[str, Any]:
    return {"id": f"c{i}", "shape": "circle", "center": [19.0, 1.0], "radius": radius}


def test_counts_are_bounded() -> None:
    many = [circle(i) for i in range(MAX_OBSTACLES + 1)]
    assert faults_of(lambda d: d.__setitem__("obstacles", many)) == [
        f"obstacles: must have at most {MAX_OBSTACLES} items (got {MAX_OBSTACLES + 1})"
    ]
    robot = ROUND["robots"][0]
    robots = [{**robot, "id": f"r{i}"} for i in range(MAX_ROBOTS + 1)]
    assert faults_of(lambda d: d.__setitem__("robots", robots)) == [
        f"robots: must have at most {MAX_ROBOTS} items (got {MAX_ROBOTS + 1})"
    ]
    n = MAX_POLYGON_VERTICES + 1
    comb = [[19.0 + 0.5 * k / n, 1.0 + 0.1 * (k % 2)] for k in range(n)] + [[19.5, 0.5]]
    polygon = {"id": "p", "shape": "polygon", "vertices": comb}
    assert faults_of(lambda d: d["obstacles"].append(polygon)) == [
        f"obstacles[1].vertices: must have at most {MAX_POLYGON_VERTICES} items (got {n + 1})"
    ]


def test_vertices_in_all_are_bounded() -> None:
    """Over the budget, polygon simplicity (GEOS, super-linear) is not even tried."""
    ring = [[19.0 + 0.5 * k / 999, 1.0 + 0.001 * (k % 2)] for k in range(999)] + [[19.5, 0.5]]
    count = MAX_TOTAL_VERTICES // len(ring) + 1
    polygons = [{"id": f"p{i}", "shape": "polygon", "vertices": ring} for i in range(count)]
    total = count * len(ring)
    assert faults_of(lambda d: d.__setitem__("obstacles", polygons)) == [
        f"obstacles: too many polygon vertices in all: {total}; "
        f"at most {MAX_TOTAL_VERTICES} are allowed"
    ]


def test_more_than_100_faults_are_counted_not_listed() -> None:
    bad = [circle(i, -1.0) for i in range(10_000)]
    with pytest.raises(ScenarioError) as err:
        validate_scenario({**copy.deepcopy(ROUND), "obstacles": bad})
    faults = err.value.faults
    assert err.value.total == 10_000
    assert len(faults) == MAX_REPORTED_FAULTS + 1
    assert faults[0] == "obstacles[0].radius: must be > 0"
    assert faults[99] == "obstacles[99].radius: must be > 0"
    assert faults[-1] == "... and 9900 more faults"


def test_validate_cli_reports_the_first_100(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "many.json"
    path.write_text(json.dumps({**ROUND, "obstacles": [circle(i, -1.0) for i in range(250)]}))
    assert main(["validate", str(path)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 101 and lines[-1] == f"{path}: ... and 150 more faults"


def count_comparisons(n: int, monkeypatch: pytest.MonkeyPatch) -> int:
    """Fault equality tests made while validating ``n`` faulty obstacles."""
    calls = [0]
    original = faults_module.Fault.__eq__

    def counting(self: object, other: object) -> bool:
        calls[0] += 1
        return original(self, other)  # type: ignore[arg-type]

    monkeypatch.setattr(faults_module.Fault, "__eq__", counting)
    obstacles = [{**circle(i, -1.0), "center": [1, 2, 3]} for i in range(n)]
    with pytest.raises(ScenarioError) as err:  # a document and a structural fault each
        validate_scenario({**copy.deepcopy(ROUND), "obstacles": obstacles})
    assert err.value.total == 2 * n
    assert err.value.faults[:2] == [
        "obstacles[0].center: expected 2 coordinates, got 3",
        "obstacles[0].radius: must be > 0",
    ]
    monkeypatch.undo()
    return calls[0]


def test_fault_collection_is_linear(monkeypatch: pytest.MonkeyPatch) -> None:
    """Quadratic de-duplication compared every fault with every other (2,000² at 2,000)."""
    small, large = count_comparisons(500, monkeypatch), count_comparisons(2000, monkeypatch)
    assert large <= 4 * small + 100
    assert large <= 10 * 2 * 2000


def test_schema_states_the_limits() -> None:
    schema = scenario_schema()
    props = schema["properties"]
    assert props["obstacles"]["maxItems"] == MAX_OBSTACLES
    assert props["robots"]["maxItems"] == MAX_ROBOTS
    assert props["name"]["maxLength"] == MAX_ID_LENGTH
    circle_def = schema["$defs"]["CircleObstacle"]["properties"]
    assert circle_def["id"]["maxLength"] == MAX_ID_LENGTH
    assert circle_def["center"]["items"]["maximum"] == MAX_COORD
    assert circle_def["radius"]["maximum"] == MAX_COORD
    polygon = schema["$defs"]["PolygonObstacle"]["properties"]
    assert polygon["vertices"]["maxItems"] == MAX_POLYGON_VERTICES
    assert "polygon vertices in all 100000" in schema["description"]


def test_a_run_of_more_than_1e7_steps_is_refused() -> None:
    """``dt = 1e-5`` with a long duration once ran for hours; the file is refused."""
    assert faults_of(lambda d: d["sim"].update(dt=1e-5, duration=1000.0)) == [
        "sim.duration: duration/dt is 1e+08 steps; at most 1e+07 are allowed"
    ]
