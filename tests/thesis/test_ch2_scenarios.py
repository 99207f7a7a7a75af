"""The Chapter 2 scenarios: Fig. 2.9/2.10, Fig. 2.11, the §2.5 experiment, Theorem 2.2.1.

Each shipped run is simulated once per session (the `runs` fixture, tests/runs.py) and
several tests, here and in test_regression, read it.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sandbox.core.analysis.conditions.base import check_conditions
from sandbox.core.controllers.switching.controller import SwitchingParams, delta_bound
from sandbox.core.fields.potentials import repulsive
from sandbox.core.geometry import stack_distances
from sandbox.report.analysis import condition_inputs
from sandbox.scenario import load_scenario
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario, with_controller
from sandbox.sim.trace import summary
from tests.runs import ScenarioRuns

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
CH2 = sorted(SCENARIOS.glob("ch2_*.json"))
SPEED_SLACK = 1e-9


def simulate(
    name: str, *, controller: str | None = None, duration: float | None = None, record=True
):
    setup = setup_from_scenario(load_scenario(SCENARIOS / name), duration=duration)
    if controller is not None:
        setup = with_controller(setup, controller)
    sim = Simulation(setup, record=record)
    sim.run()
    return sim


def recorded(runs: ScenarioRuns, name: str) -> Simulation:
    """The session's finished run of ``name``, with its history (tests/runs.py)."""
    sim = runs[name].finish()
    assert sim.record and sim.history
    return sim


@pytest.fixture(scope="module")
def escape_2d(runs: ScenarioRuns) -> Simulation:
    return recorded(runs, "ch2_escape_2d")


@pytest.fixture(scope="module")
def escape_3d(runs: ScenarioRuns) -> Simulation:
    return recorded(runs, "ch2_escape_3d")


@pytest.fixture(scope="module")
def experiment(runs: ScenarioRuns) -> Simulation:
    return recorded(runs, "ch2_experiment_unicycle")


def telemetry(sim: Simulation, i: int) -> list[tuple[float, dict]]:
    """Robot ``i``'s telemetry rows with the time of the step that produced them."""
    dt = sim.setup.config.dt
    return [(h["t"] - dt, h["telemetry"][i]) for h in sim.history if h["telemetry"][i] is not None]


def switches(rows: list[tuple[float, dict]]) -> list[tuple[str, float, float]]:
    out = []
    for t, tel in rows:
        for ev in tel.get("events", []):
            if ev in ("switch_AB", "switch_BA"):
                out.append((ev, t, tel["lyapunov"]))
    return out


def assert_reaches_goal_safely(sim: Simulation) -> list[dict]:
    s = summary(sim, 0.0)
    for r in s["robots"]:
        assert r["reached_goal"], r
        assert r["final_distance"] <= sim.setup.config.goal_tolerance
        assert not r["collided"] and r["min_clearance"] > 0.0, r
        vbar = next(x.model_params.max_speed for x in sim.setup.robots if x.id == r["id"])
        assert r["max_speed"] <= vbar + SPEED_SLACK, r
        assert r["trapped_events"] >= 1, r
    return s["robots"]


@pytest.mark.parametrize("path", CH2, ids=[p.stem for p in CH2])
def test_ch2_scenarios_load(path: Path) -> None:
    sc = load_scenario(path)
    assert sc.version == 1 and sc.description and sc.title
    assert len(CH2) == 5


# -- Assumption 2 and Lemma 2.3.1: ‖u1‖ ≤ ār --------------------------------------

#: ār per scenario (m/s²): the round value just above (ka + ξ)·v̄r of Lemma 2.3.1 (1)
#: with the §2.4 gains, 18.32 (v̄r = 2 m/s) and 0.916 (§2.5, V̄ = 0.1 m/s).
A_BAR = {
    "ch2_escape_2d": 20.0,
    "ch2_escape_3d": 20.0,
    "ch2_example1_saddle": 20.0,
    "ch2_example2_local_min": 20.0,
    "ch2_experiment_unicycle": 1.0,
}


@pytest.mark.parametrize("path", CH2, ids=[p.stem for p in CH2])
def test_ch2_scenarios_respect_the_acceleration_bound(path: Path, runs: ScenarioRuns) -> None:
    """Every step: ``max_accel`` of ``run --json`` ≤ ār, and the bound is reached."""
    sc = load_scenario(path)
    assert {r.model.max_accel for r in sc.robots} == {A_BAR[path.stem]}
    for robot in runs[path.stem].summary()["robots"]:
        # measured: exactly ār to rounding (the start's ‖u1‖ was 44–89 m/s² unclipped)
        assert robot["max_accel"] <= A_BAR[path.stem] * (1 + 1e-12), robot
        assert robot["max_accel"] >= A_BAR[path.stem] * (1 - 1e-9), robot
        assert robot["limit_steps"]["accel"] > 0 and not robot["collided"], robot


@pytest.mark.parametrize("path", CH2, ids=[p.stem for p in CH2])
def test_lemma_2_3_1_is_checked_against_the_scenario_bound(path: Path) -> None:
    """(1) (ka + ξ)v̄ < ār holds with the numbers; (2) Fa + Fr ≤ min(ξv̄, ār − ξv̄) fails."""
    setup = setup_from_scenario(load_scenario(path))
    inputs = condition_inputs(setup, 0)
    a_bar = A_BAR[path.stem]
    vbar = setup.robots[0].model_params.max_speed
    kind = setup.robots[0].controller.kind
    ids = ["lemma-2.3.1-1", "lemma-2.3.1-2"] if kind == "switching" else ["lemma-2.3.1-2"]
    got = {c.id: c for c in check_conditions(inputs, ids)}
    assert set(got) == set(ids)
    if kind == "switching":
        one = got["lemma-2.3.1-1"]
        assert one.holds, one.detail
        assert one.values["lhs"] == pytest.approx((6.0 + 3.16) * vbar)
        assert f"< ā = {a_bar:g}" in one.detail
    two = got["lemma-2.3.1-2"]
    # Fa alone exceeds ξv̄ (the attraction over the workspace): the bound is active
    assert not two.holds and two.values["rhs"] == pytest.approx(
        min(3.16 * vbar, a_bar - 3.16 * vbar)
    )
    assert two.values["Fa"] > two.values["rhs"]


# -- Fig. 2.9 / 2.10 ------------------------------------------------------------


def test_escape_2d_matches_the_thesis_setup() -> None:
    sc = load_scenario(SCENARIOS / "ch2_escape_2d.json")
    assert sc.dimension == 2
    assert [list(r.start_state().position) for r in sc.robots] == [[1, 1], [25, 5], [7, 36]]
    assert all(not any(r.start_state().velocity) for r in sc.robots)
    assert list(sc.targets[0].position) == [27.5, 28]
    assert {o.shape for o in sc.obstacles} >= {"rectangle", "circle", "polygon"}
    assert all(r.controller.kind == "switching" for r in sc.robots)


def test_standard_law_traps_all_three_robots_of_fig_2_9() -> None:
    sim = simulate("ch2_escape_2d.json", controller="pfm", duration=40.0, record=False)
    assert sim.t == pytest.approx(40.0)  # nobody arrived, so the run went to the end
    speed = np.linalg.norm(sim.velocities(), axis=1)
    dist = sim.distances_to_goal()
    assert np.all(speed < 1e-3), speed  # at rest ...
    assert np.all(dist > 10.0), dist  # ... far from the goal
    assert not sim.collided.any()
    # At rest in a repelling region (0 < d < D): a local minimum of P (Def. 7).
    shapes = sim.setup.world.shapes_at(sim.t)[0]
    clearance = stack_distances(shapes, sim.positions()).value.min(axis=1) - 0.5
    assert np.all((clearance > 0) & (clearance < 1.5)), clearance


def test_switching_brings_all_three_robots_of_fig_2_10_home(escape_2d: Simulation) -> None:
    robots = assert_reaches_goal_safely(escape_2d)
    assert [r["trapped_events"] for r in robots] == [1, 1, 1]
    assert all(r["time_to_goal"] < 80.0 for r in robots)
    assert escape_2d.t < escape_2d.setup.config.duration  # all at rest at the goal early


def test_V_drops_at_every_return_to_stage_a(escape_2d, escape_3d, experiment) -> None:
    """Switch back to A only when V(t) < V(t_AB) (§2.3.1, item 4c)."""
    checked = 0
    for sim in (escape_2d, escape_3d, experiment):
        for i in range(len(sim.setup.robots)):
            sw = switches(telemetry(sim, i))
            kinds = [k for k, _, _ in sw]
            assert kinds == ["switch_AB", "switch_BA"] * (len(sw) // 2), kinds
            for (_, t_ab, v_ab), (_, t_ba, v_ba) in zip(sw[::2], sw[1::2], strict=True):
                assert t_ba > t_ab and v_ba < v_ab
                checked += 1
    assert checked >= 6  # 3 + 1 + 2 escapes


def test_planned_goal_stays_on_its_level_set(escape_2d, escape_3d, experiment) -> None:
    """qp slides along Pr = Pr(qp(t_AB)), checked with an independent evaluation of Pr."""
    worst = 0.0
    samples = 0
    for sim in (escape_2d, escape_3d, experiment):
        shapes = sim.setup.world.shapes_at(0.0)[0]
        for i, robot in enumerate(sim.setup.robots):
            p = robot.controller_params
            rows = [tel for _, tel in telemetry(sim, i) if tel["stage"] == "B"]
            qp = np.array([tel["planned_goal"] for tel in rows])
            level = np.array([tel["contour_repulsive"] for tel in rows])
            dist = stack_distances(shapes, qp)  # no cutoff: exact distances
            dist = replace(dist, value=dist.value - robot.model_params.radius)
            pr = repulsive(dist, p.D, p.k2)
            err = np.abs(pr.value - level) / np.linalg.norm(pr.gradient, axis=1)
            worst = max(worst, float(err.max()))
            samples += len(rows)
            # The controller's own report agrees.
            assert max(tel["level_error"] for tel in rows) < 1e-6
    assert samples > 5000
    assert worst < 1e-6  # metres


def test_tracking_error_stays_in_the_epsilon_band_with_the_default_delta(escape_2d) -> None:
    p = SwitchingParams()
    assert p.delta > 10 * delta_bound(p, 2.0)  # far above the conservative bound (2.3.4) ...
    for i in range(3):
        rows = [tel for _, tel in telemetry(escape_2d, i) if tel["stage"] == "B"]
        err = np.array([tel["tracking_error"] for tel in rows])
        assert err.max() < p.epsilon  # ... yet ‖qr − qp‖ stays inside the band
        assert err.max() > 0.1  # (a real lag, not a vacuous check)
        assert all(tel["delta"] in (p.delta, 0.0) for tel in rows)
        assert all(tel["delta_bound"] == pytest.approx(0.0923, abs=1e-4) for tel in rows)
        assert all(np.isfinite(tel["VT"]) and tel["VT"] >= 0.0 for tel in rows)


def test_telemetry_is_nan_free_where_defined(escape_2d) -> None:
    for _, tel in telemetry(escape_2d, 0):
        assert tel["stage"] in ("A", "B") and tel["lyapunov"] is not None
        if tel["stage"] == "A":
            assert tel["planned_goal"] is None and tel["contour_repulsive"] is None
        else:
            assert tel["planned_goal"] is not None and tel["contour_repulsive"] > 0.0


# -- Fig. 2.11 ------------------------------------------------------------------


def test_escape_3d_is_a_trap_for_the_standard_law() -> None:
    sim = simulate("ch2_escape_3d.json", controller="pfm", duration=30.0, record=False)
    assert np.linalg.norm(sim.velocities()[0]) < 1e-3
    np.testing.assert_allclose(sim.positions()[0, :2], [20.0, 20.0], atol=1e-3)  # under the cube
    assert sim.distances_to_goal()[0] > 15.0


def test_escape_3d_reaches_the_goal(escape_3d: Simulation) -> None:
    sc = load_scenario(SCENARIOS / "ch2_escape_3d.json")
    shapes = [o.shape for o in sc.obstacles]
    assert shapes.count("box") == 6 and shapes.count("sphere") == 4
    robots = assert_reaches_goal_safely(escape_3d)
    assert robots[0]["trapped_events"] == 1


# -- §2.5 -----------------------------------------------------------------------


def test_differential_drive_experiment_escapes_twice_and_arrives(experiment: Simulation) -> None:
    robot = experiment.setup.robots[0]
    assert robot.model.kind == "differential_drive"
    assert robot.model_params.max_speed == 0.1 and robot.controller_params.D == 0.4
    robots = assert_reaches_goal_safely(experiment)
    assert robots[0]["trapped_events"] == 2  # like Fig. 2.13 (c) and (h): trapped twice
    rows = [tel for _, tel in telemetry(experiment, 0) if tel["stage"] == "B"]
    assert max(tel["tracking_error"] for tel in rows) < robot.controller_params.epsilon


# -- Theorem 2.2.1 --------------------------------------------------------------


def test_example_1_saddle_is_passed(runs: ScenarioRuns) -> None:
    r = runs["ch2_example1_saddle"].summary()["robots"][0]  # the session's run (tests/runs.py)
    assert r["reached_goal"] and not r["collided"]


def test_example_2_local_minimum_holds_the_robot_at_q_star() -> None:
    sim = simulate("ch2_example2_local_min.json", duration=25.0, record=False)
    np.testing.assert_allclose(sim.positions()[0], [0.0, 22.7986], atol=2e-3)
    assert np.linalg.norm(sim.velocities()[0]) < 1e-3
    p = sim.setup.robots[0].controller_params
    assert (p.k1, p.k2, p.D) == (1.0, 100.0, 10.0)
    assert sim.setup.robots[0].model_params.radius == 0.0
