"""Inputs the review found mishandled: each is refused with its JSON path or flag."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sandbox.scenario import ScenarioError, parse_scenario, scenario_schema

ROOT = Path(__file__).resolve().parents[1]
ROUND = json.loads((ROOT / "scenarios" / "round_obstacle.json").read_text())


def faults_of(mutate) -> list[str]:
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


def test_committed_schema_is_current() -> None:
    """Scenario files point their ``$schema`` at static/scenario.schema.json."""
    committed = json.loads((ROOT / "static" / "scenario.schema.json").read_text())
    assert committed == scenario_schema(), (
        "run: reactive-sandbox schema > static/scenario.schema.json"
    )
    for path in (ROOT / "scenarios").glob("*.json"):
        ref = json.loads(path.read_text()).get("$schema")
        if ref is not None:
            assert (path.parent / ref).resolve() == (ROOT / "static" / "scenario.schema.json")


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "scenarios/round_obstacle.json", "--duration", "inf"], "finite number > 0"),
        (["run", "scenarios/round_obstacle.json", "--duration", "1e12"], "more than 1e+07 steps"),
        (["run", "scenarios/round_obstacle.json", "--out", "/nonexistent/x.json"], "no directory"),
        (["run", "scenarios/round_obstacle.json", "--out", "tests/data"], "--out must end in"),
        (["serve", "--port", "99999"], "0..65535"),
        (["serve", "--host", "256.1.1.1"], "is not an address"),
    ],
)
def test_bad_flags_exit_2_at_once(args: list[str], message: str) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "sandbox", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )
    assert res.returncode == 2, res.stderr
    assert message in res.stderr and "Traceback" not in res.stderr


def test_out_directory_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "d.json"
    target.mkdir()
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "sandbox",
            "run",
            "scenarios/round_obstacle.json",
            "--out",
            str(target),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )
    assert res.returncode == 2 and "it is a directory" in res.stderr


def test_pfm_reports_each_trap_once() -> None:
    """`trapped_events` counts how often the standard law came to rest off the goal."""
    from sandbox.core.geometry import Rectangle
    from sandbox.sim.engine import Simulation
    from sandbox.sim.trace import summary
    from tests.engine_util import point_mass_setup

    wall = Rectangle((10, 10), (1.0, 8.0), 0.0)
    sim = Simulation(point_mass_setup([(3, 10)], (17, 10), [wall], duration=40), record=False)
    sim.run()
    r = summary(sim, 0.0)["robots"][0]
    assert r["trapped_events"] == 1 and not r["reached_goal"]
