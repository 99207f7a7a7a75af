"""Chapters 4 and 5 as a vehicle drives them: issue #12's "Done when", on every scenario.

Each check reads the session's run of the shipped scenario (tests/runs.py: simulated
once per session, ``run --json``'s summary and the final telemetry), so this module
adds no simulation of its own.  The peaks of the summary are taken over every step
(the engine measures each step), so "within the limit at every step" is "the peak is
within the limit".

- no collision, minimum clearance ≥ 0.1 m;
- speed, turn rate and (where the model has wheels) wheel speed within the model's
  limits: Ch. 4's dynamic unicycle has the §4.4.2 wheels (r = 0.6 m, L = 1.821 m,
  Ω = 50/3 rad/s), whose turn rate is at most 2rΩ/L ≈ 10.98 rad/s; Ch. 5's kinematic
  unicycle has v̄r = 0.2 m/s, ω̄r = 6 rad/s and no wheels (§5.4 gives none);
- region entries (the ``switches`` telemetry counts entries and exits), with the
  hysteresis h = 0.3 m, at most :data:`PER_OBSTACLE` per obstacle passed: 6 in
  Ch. 4, 2 in Ch. 5.  Ch. 5 meets its bound with the boundary-following avoidance
  heading (``avoidance: "tangential"``, sandbox/core/controllers/polar/avoid.py);
  with the thesis's radial heading (5.3.16) it U-turns at the band's edge (75 /
  223 / 351 entries at h = 0, and h alone does not cure it: Fig. 5.5 at h = 0.3 m
  made 15);
- ``run --check`` passes: every robot reached its goal (for a moving target, a
  stay of 2 s within tolerance that began after the start).
"""

from __future__ import annotations

import math

import pytest

from tests.runs import ScenarioRuns

#: The bound on region entries per obstacle passed, per chapter.
PER_OBSTACLE = {"ch4": 6, "ch5": 2}
#: Obstacles each scenario's robot passes (enters the repelling / avoidance region of),
#: and the entries measured with the shipped gains (h = 0.3 m everywhere; Ch. 5 with
#: the tangential avoidance heading) and with the thesis's literal rule.
PASSED = {
    "ch4_fig4_7_static": 3,  # 15 entries (h = 0: 82)
    "ch4_fig4_8_moving": 6,  # 20 entries (h = 0: 106)
    "ch5_fig5_5_detour": 1,  # 1 entry (radial, h = 0: 75; radial, h = 0.3: 15)
    "ch5_fig5_6_sine_target": 2,  # (4, 4), (15, 15): 2 entries (radial, h = 0: 223)
    "ch5_fig5_7_moving_obstacles": 5,  # (4, 4), (15, 15), the movers: 4 (radial, h = 0: 351)
}
CLEARANCE = 0.1
SLACK = 1 + 1e-9


@pytest.mark.parametrize("name", PASSED)
def test_collision_free_with_clearance_and_run_check_passes(name: str, runs: ScenarioRuns) -> None:
    summary = runs[name].summary()
    for robot in summary["robots"]:
        assert not robot["collided"], robot
        assert robot["min_clearance"] >= CLEARANCE, robot
        assert robot["reached_goal"], robot  # `run --check` exits 0 exactly then
        assert robot["time_to_goal"] > 0.0, robot  # a stay that began after the start


@pytest.mark.parametrize("name", PASSED)
def test_speed_turn_rate_and_wheels_within_the_model_limits(name: str, runs: ScenarioRuns) -> None:
    run = runs[name]
    summary = run.summary()
    for setup, robot in zip(run.sim.setup.robots, summary["robots"], strict=True):
        p = setup.model_params
        assert robot["max_speed"] <= p.max_speed * SLACK, robot  # type: ignore[attr-defined]
        turn = p.max_turn_rate  # type: ignore[attr-defined]
        if name.startswith("ch4"):
            big, r, L = p.max_wheel_speed, p.wheel_radius, p.axle_length  # type: ignore[attr-defined]
            assert (big, r, L) == (50 / 3, 0.6, 1.821)  # §4.4.2
            assert robot["max_wheel_speed"] <= big * SLACK, robot
            turn = 2 * r * big / L if turn is None else min(turn, 2 * r * big / L)
        else:
            assert (p.max_speed, turn) == (0.2, 6.0)  # §5.4
            assert robot["max_wheel_speed"] is None  # a kinematic unicycle: no wheels
        assert turn is not None and math.isfinite(turn)
        assert robot["max_turn_rate"] <= turn * SLACK, robot


@pytest.mark.parametrize("name", PASSED)
def test_region_entries_are_a_handful_per_obstacle_passed(name: str, runs: ScenarioRuns) -> None:
    sim = runs[name].finish()
    summary = runs[name].summary()
    for i, setup in enumerate(sim.setup.robots):
        tel = sim.telemetry[i]
        assert tel is not None
        switches = float(tel.scalars["switches"][0])
        entries = math.ceil(switches / 2)  # each entry is followed by an exit
        r = summary["robots"][i]
        print(  # the figures of the report (pytest -s)
            f"{name}: entries {entries}, clearance {r['min_clearance']:.3f} m, goal "
            f"{r['time_to_goal']} s, speed {r['max_speed']:.4f}, turn {r['max_turn_rate']:.4f}, "
            f"wheel {r['max_wheel_speed']}, accel {r['max_accel']:.4g}, limits {r['limit_steps']}"
        )
        gains = setup.controller_params
        assert gains.hysteresis == 0.3  # type: ignore[attr-defined]
        if name.startswith("ch5"):
            assert gains.avoidance == "tangential"  # type: ignore[attr-defined]
        bound = PER_OBSTACLE[name[:3]] * PASSED[name]
        assert 1 <= entries <= bound, (name, entries, bound)
