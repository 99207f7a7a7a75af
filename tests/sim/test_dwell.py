"""Success for moving targets: a stay of ``sim.dwell_time`` within tolerance (issue #12).

A robot that starts within ``goal_tolerance`` of a moving target (Ch. 4's vehicle
starts on its leader, Ch. 5's robot on the sine target) has not tracked anything
yet: ``run --json``, ``--check``, basins and the browser's status must not report
success after 1 s.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sandbox.cli.main import main
from sandbox.scenario import load_scenario
from sandbox.sim.basin_labels import REACHED, label_outcomes
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario
from sandbox.sim.stats import MOVING_TARGET_DWELL, RunStats, dwell_times
from sandbox.ui.plots import status_text

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
MOVING = ("ch4_fig4_8_moving.json", "ch5_fig5_7_moving_obstacles.json")


def test_default_dwell_is_two_seconds_for_moving_targets_only() -> None:
    static = np.array([True, False])
    assert dwell_times(None, static).tolist() == [0.0, MOVING_TARGET_DWELL] == [0.0, 2.0]
    assert dwell_times(0.5, static).tolist() == [0.5, 0.5]


def test_stay_must_begin_after_the_start_and_last_the_dwell() -> None:
    s = RunStats.empty(3, np.array([0.0, 1.0, 1.0]))
    # robot 0: no dwell, counts at t = 0; robot 1 starts inside; robot 2 outside.
    inside = {0.0: [1, 1, 0], 0.5: [1, 1, 1], 1.0: [1, 0, 0], 1.5: [1, 1, 1], 2.4: [1, 1, 1]}
    for t, row in inside.items():
        s.reach(np.array(row, dtype=bool), t)
    assert s.time_to_goal[0] == 0.0
    assert np.isnan(s.time_to_goal[1]) and np.isnan(s.time_to_goal[2])  # 0.9 s < 1 s
    s.reach(np.ones(3, dtype=bool), 2.5)
    assert s.time_to_goal.tolist() == [0.0, 1.5, 1.5]  # when the stay began
    assert s.reached(np.zeros(3, dtype=bool)).tolist() == [False, True, True]


@pytest.mark.parametrize("name", MOVING)
def test_one_second_run_is_not_a_success(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    path = str(SCENARIOS / name)
    assert main(["run", path, "--duration", "1", "--json"]) == 0
    robot = json.loads(capsys.readouterr().out)["robots"][0]
    assert robot["final_distance"] < 0.5  # within tolerance: the old rule said success
    assert robot["reached_goal"] is False and robot["time_to_goal"] is None
    assert robot["dwell_time"] == 2.0
    assert main(["run", path, "--duration", "1", "--check"]) == 1
    capsys.readouterr()

    sim = Simulation(setup_from_scenario(load_scenario(SCENARIOS / name), duration=1.0))
    sim.run()
    state = SimpleNamespace(
        sim=sim, setup=sim.setup, playing=False, finished=True, events=[], robot=0,
        telemetry_of=lambda robot: None,
    )  # fmt: skip
    assert "reached goal" not in status_text(state)  # type: ignore[arg-type]


def test_basin_labels_use_the_dwell_rule() -> None:
    final = np.zeros((2, 2))
    goal = np.zeros(2)
    args = (np.zeros(2), np.zeros(2, dtype=bool), goal, 0.5, np.zeros((0, 2)), 0.5)
    lab, _ = label_outcomes(final, *args)
    assert (lab == REACHED).all()  # at the goal at the end: the static rule
    lab, _ = label_outcomes(final, *args, np.array([True, False]))
    assert lab[0] == REACHED and lab[1] != REACHED
