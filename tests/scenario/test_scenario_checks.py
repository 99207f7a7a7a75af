"""Scenario values the checks refuse (sandbox/scenario/checks.py), each with its JSON path."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sandbox.scenario import ScenarioError, parse_scenario

ROOT = Path(__file__).resolve().parents[2]
ROUND = json.loads((ROOT / "scenarios" / "round_obstacle.json").read_text())


def faults_of(mutate: Callable[[dict[str, Any]], object]) -> list[str]:
    """The faults of round_obstacle.json after ``mutate`` changed its document."""
    doc = json.loads(json.dumps(ROUND))
    mutate(doc)
    with pytest.raises(ScenarioError) as err:
        parse_scenario(json.dumps(doc))
    return err.value.faults


def test_version_true_is_not_1() -> None:
    assert faults_of(lambda d: d.__setitem__("version", True)) == ["version: must be the number 1"]


def test_goal_inside_an_obstacle_is_refused() -> None:
    faults = faults_of(lambda d: d["targets"][0].__setitem__("position", [10, 8.5]))
    assert any(
        f.startswith("targets[0].position: target goal lies inside obstacle c1") for f in faults
    )


def test_start_and_target_outside_bounds_are_refused() -> None:
    faults = faults_of(lambda d: d["robots"][0]["start"].__setitem__("position", [-5, 3]))
    assert faults == ["robots[0].start.position: robot r1 starts outside bounds"]
    faults = faults_of(lambda d: d["targets"][0].__setitem__("position", [30, 3]))
    assert faults == ["targets[0].position: target goal lies outside bounds"]
