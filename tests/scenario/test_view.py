"""The optional top-level ``view`` of a scenario (sandbox/scenario/viewport.py): what it
accepts, each fault with its JSON path, and that it changes nothing of a run."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from sandbox.scenario import ScenarioError, View, parse_scenario, scenario_schema, view_of

ROOT = Path(__file__).resolve().parents[2]
ROUND = json.loads((ROOT / "scenarios" / "round_obstacle.json").read_text())
ESCAPE_3D = json.loads((ROOT / "scenarios" / "ch2_escape_3d.json").read_text())


def with_view(view: Any, base: dict[str, Any] = ROUND) -> str:
    doc = json.loads(json.dumps(base))
    doc["view"] = view
    # json.dumps writes NaN and Infinity, as a hand-written file might hold them
    return json.dumps(doc)


def faults(view: Any, base: dict[str, Any] = ROUND) -> list[str]:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(with_view(view, base))
    return err.value.faults


def test_a_good_view_is_read() -> None:
    s = parse_scenario(with_view({"center": [10, 7.5], "width": 12}))
    assert s.view == View(center=(10.0, 7.5), width=12.0)
    s3 = parse_scenario(with_view({"center": [1, 2, 3], "width": 0.5}, ESCAPE_3D))
    assert s3.view is not None and s3.view.center == (1.0, 2.0, 3.0)


def test_absent_is_none_and_round_trips_absent() -> None:
    s = parse_scenario(json.dumps(ROUND))
    assert s.view is None
    assert "view" not in s.to_json_data()
    v = parse_scenario(with_view({"center": [10, 7.5], "width": 12}))
    assert v.to_json_data()["view"] == {"center": [10.0, 7.5], "width": 12.0}
    assert parse_scenario(json.dumps(v.to_json_data())) == v


@pytest.mark.parametrize(
    ("view", "expected"),
    [
        ({"center": [1, 2, 3], "width": 5}, "view.center: expected 2 coordinates, got 3"),
        ({"center": [1], "width": 5}, "view.center: "),
        ({"center": [1, 2, 3, 4], "width": 5}, "view.center: "),
        ({"center": [1, 2], "width": 0}, "view.width: "),
        ({"center": [1, 2], "width": -3}, "view.width: "),
        ({"center": [1, 2], "width": float("nan")}, "view.width: must be a finite number"),
        ({"center": [1, float("inf")], "width": 5}, "view.center[1]: must be a finite number"),
        ({"center": [1, 2]}, "view.width: "),
        ({"center": [1, 2], "width": 5, "zoom": 2}, "view.zoom: "),
        ({"center": [1, 2], "width": "5"}, "view.width: "),
    ],
)
def test_bad_views_name_their_json_path(view: dict[str, Any], expected: str) -> None:
    got = faults(view)
    assert len(got) == 1, got
    assert got[0].startswith(expected), got


def test_a_3d_scenario_needs_three_coordinates() -> None:
    got = faults({"center": [1, 2], "width": 5}, ESCAPE_3D)
    assert got == ["view.center: expected 3 coordinates, got 2"]


def test_width_zero_and_negative_say_it_must_be_positive() -> None:
    for width in (0, -1e-9):
        (fault,) = faults({"center": [1, 2], "width": width})
        assert fault == "view.width: must be > 0", fault


def test_the_schema_describes_it() -> None:
    schema = scenario_schema()
    assert "view" in schema["properties"]
    assert "view" not in schema.get("required", [])
    props = schema["$defs"]["View"]["properties"]
    assert set(props) == {"center", "width"}
    assert props["width"]["exclusiveMinimum"] == 0
    assert schema["$defs"]["View"]["additionalProperties"] is False


def test_view_of_reads_data_and_tolerates_anything() -> None:
    assert view_of({"view": {"center": [1, 2], "width": 3}}) == View(center=(1.0, 2.0), width=3.0)
    assert view_of(None) is None
    assert view_of({}) is None
    assert view_of({"view": {"center": [1, 2], "width": -1}}) is None
    assert view_of({"view": {"center": 7, "width": 1}}) is None
    assert view_of({"view": [1, 2]}) is None


def test_the_view_changes_nothing_of_a_run() -> None:
    from sandbox.sim.setup import setup_from_scenario

    plain = setup_from_scenario(parse_scenario(json.dumps(ROUND)))
    viewed = setup_from_scenario(parse_scenario(with_view({"center": [3, 3], "width": 2})))
    assert plain.world.bounds[0].tolist() == viewed.world.bounds[0].tolist()
    assert plain.config == viewed.config
    assert [r.x0.tolist() for r in plain.robots] == [r.x0.tolist() for r in viewed.robots]
