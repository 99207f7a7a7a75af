"""The Ch. 4 tracking law (4.3.4): Fig. 4.7/4.8, the Lyapunov function (4.3.18), Fig. 4.3."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.controllers import get_controller
from sandbox.core.controllers.tracking.controller import TrackingParams, boundary_point, init, step
from sandbox.core.fields.potentials import repulsive
from sandbox.core.geometry.shapes2d import Circle, Rectangle
from sandbox.core.motion import Waypoints
from sandbox.core.robots.models import DoubleIntegratorParams, get_model
from sandbox.core.types import RobotState
from sandbox.core.world import Limits, Obstacle, Target, World, WorldView
from sandbox.sim.engine import RobotSetup, Setup, SimConfig, Simulation
from tests.runs import ScenarioRuns


@pytest.fixture(scope="module")
def fig47(runs: ScenarioRuns) -> Simulation:
    return runs["ch4_fig4_7_static"].finish()


@pytest.fixture(scope="module")
def fig48(runs: ScenarioRuns) -> Simulation:
    return runs["ch4_fig4_8_moving"].finish()


def test_registered_with_thesis_defaults() -> None:
    spec = get_controller("tracking")
    assert spec.output == "accel" and spec.dims == frozenset({2, 3})
    assert spec.stage_names == ("track", "ride")
    p = TrackingParams()
    assert (p.ka, p.kr, p.D, p.xi, p.epsilon) == (100.0, 20.0, 1.0, 80.0, 0.1)


@pytest.mark.parametrize(("which", "clearance"), [("fig47", 0.9), ("fig48", 0.1)])
def test_figures_collision_free_and_tracking_at_the_end(
    which: str, clearance: float, request: pytest.FixtureRequest
) -> None:
    sim: Simulation = request.getfixturevalue(which)
    assert sim.t == pytest.approx(69.83, abs=0.011)
    assert not sim.collided[0]
    # measured ≈ 0.97 m (4.7) and ≈ 0.15 m (4.8, a moving obstacle's pass)
    assert sim.min_clearance[0] >= clearance >= 0.1
    tol = sim.setup.config.goal_tolerance
    assert tol == 0.5
    assert sim.distances_to_goal()[0] < tol  # ≈ 0.007 m (4.7), ≈ 0.19 m (4.8)
    assert sim.reached()[0]  # stayed 2 s within 0.5 m (from t ≈ 14 s / 20 s)


# Wheel speeds, turn rates and region entries of both figures: tests/thesis/test_ch4_ch5_runs.py


def _point_mass_world(obstacles: tuple[Obstacle, ...]) -> World:
    leader = Target("leader", np.array([1.0, 1.0]), Waypoints(((25.0, 25.0),), 0.486, False))
    return World(
        dim=2,
        bounds=(np.array([-2.0, -2.0]), np.array([30.0, 30.0])),
        obstacles=obstacles,
        targets={"leader": leader},
    )


def test_lyapunov_nonincreasing_between_switches() -> None:
    """(4.3.18): V̇1 = −ξ‖vr − v'g‖² ≤ 0 for a point mass, static obstacles, no switch.

    The first obstacle sits 0.35 m off the leader's line: exactly on it a point mass
    stalls at the saddle in front of the obstacle (Assumption 8 excludes that).
    """
    world = _point_mass_world(
        (Obstacle("o1", Circle((10.3, 9.8), 1.0)), Obstacle("o2", Circle((22.0, 19.0), 1.0)))
    )
    spec = get_controller("tracking")
    robot = RobotSetup(
        id="pm",
        model=get_model("double_integrator"),
        model_params=DoubleIntegratorParams(radius=1.0, max_speed=None),
        controller=spec,
        controller_params=spec.params(),
        x0=np.array([1.0, 1.0, 0.5, 0.5]),
        target="leader",
    )
    sim = Simulation(Setup("v1", world, (robot,), SimConfig(dt=0.01, duration=69.83)))
    sim.run()
    rows = [h["telemetry"][0] for h in sim.history[1:]]
    V = np.array([r["lyapunov"] for r in rows])
    stage = np.array([r["stage"] for r in rows])
    quiet = np.array(["events" not in r for r in rows])
    steady = quiet[1:] & quiet[:-1] & (stage[1:] == stage[:-1])
    rises = np.diff(V)[steady]
    assert steady.sum() > 0.8 * len(steady) and np.any(stage == "ride")
    # Rounding slack only: the discrete V1 falls monotonically between switches.
    assert rises.max() <= 1e-9 * float(np.max(V))  # measured ≈ 1e-26, max V1 ≈ 800
    assert not sim.collided[0]
    assert sim.distances_to_goal()[0] < 1e-3


def _view(center: tuple[float, float], vel: tuple[float, float], goal, t: float = 0.0):
    shapes = (Circle(center, 1.0),)
    return WorldView.of(
        shapes,
        t=t,
        dim=2,
        bounds=(np.zeros(2), np.full(2, 30.0)),
        goal=np.array([goal], float),
        goal_velocity=np.array([[0.3, 0.3]]),
        goal_accel=np.zeros((1, 2)),
        obstacle_velocity=np.array([vel], float),
        obstacle_accel=np.zeros((1, 2)),
        radius=1.0,
        sensor_range=2.0,
        limits=Limits(),
        static=False,
    )


def test_ride_rule_target_inside_region_fig4_3b() -> None:
    params = TrackingParams()
    goal = (10.5, 10.0)  # inside Ω̄oi: ‖qg − qoi‖ = 0.5 < Roi + R + D = 3
    state = RobotState(np.array([[7.5, 10.0]]), np.array([[1.0, 0.0]]))  # clearance 0.5 < D
    view = _view((10.0, 10.0), (0.0, 0.5), goal)
    memory = init(state, view, params)
    _, memory, tel = step(state, view, 0.0, params, memory)
    q_star = np.array([10.0 + 3.0, 10.0])  # the ray from qoi through qg meets bd(Ω̄oi)
    expected = q_star + 0.1 * (np.array(goal) - np.array([10.0, 10.0]))
    np.testing.assert_allclose(tel.points["desired_goal"][0], expected, atol=1e-9)
    assert np.linalg.norm(expected - [10.0, 10.0]) == pytest.approx(3.05)  # ε‖qg − qoi‖ beyond q*
    assert tel.stage_names[int(tel.stage[0])] == "ride"
    # The desired point rides with the obstacle (v'g = voi) while the target moves on.
    later = _view((10.0, 11.0), (0.0, 0.5), (12.0, 12.0), t=2.0)
    u, memory, tel = step(state, later, 2.0, params, memory)
    np.testing.assert_allclose(
        tel.points["desired_goal"][0], expected + np.array([0.0, 1.0]), atol=1e-9
    )
    # (4.3.4) with v'g = voi, v̇'g = v̇oi = 0: the damping acts on vr − voi.
    e = state.position - tel.points["desired_goal"]
    pr = repulsive(later.clearance(state.position, cutoff=1.0), 1.0, 20.0)
    expected_u = -100.0 * e - pr.gradient - 80.0 * (state.velocity - np.array([[0.0, 0.5]]))
    np.testing.assert_allclose(u.value, expected_u, rtol=1e-12)
    # Leaving the region ends the ride: q'g is the live target again.
    away = RobotState(np.array([[20.0, 20.0]]), np.array([[0.3, 0.3]]))
    _, memory, tel = step(away, later, 2.01, params, memory)
    assert tel.stage_names[int(tel.stage[0])] == "track"
    np.testing.assert_allclose(tel.points["desired_goal"][0], [12.0, 12.0])
    assert memory.obstacle[0] == -1


def test_ride_rule_target_outside_region_fig4_3a() -> None:
    params = TrackingParams()
    state = RobotState(np.array([[7.5, 10.0]]), np.array([[1.0, 0.0]]))
    view = _view((10.0, 10.0), (0.5, 0.0), (10.0, 14.0))  # target 4 m from qoi > 3
    memory = init(state, view, params)
    assert memory.obstacle[0] == 0 and not memory.target_inside[0]
    later = _view((11.0, 10.0), (0.5, 0.0), (10.0, 15.0), t=2.0)
    moved = RobotState(np.array([[8.5, 10.0]]), np.array([[1.0, 0.0]]))  # still inside
    _, _, tel = step(moved, later, 2.0, params, memory)
    np.testing.assert_allclose(tel.points["desired_goal"][0], [11.0, 14.0], atol=1e-12)


def test_boundary_point_of_a_rectangle_is_at_clearance_D() -> None:
    rect = Rectangle((5.0, 5.0), (4.0, 2.0), 0.3)
    view = WorldView.of(
        (rect,), t=0.0, dim=2, bounds=(np.zeros(2), np.full(2, 10.0)),
        goal=np.array([[5.5, 5.2], [4.0, 5.0]]), goal_velocity=np.zeros((2, 2)),
        goal_accel=np.zeros((2, 2)), obstacle_velocity=np.zeros((1, 2)),
        obstacle_accel=np.zeros((1, 2)), radius=0.5, sensor_range=2.0, limits=Limits(),
    )  # fmt: skip
    q = boundary_point(view, 0, view.goal, np.ones((2, 2)), 1.0)
    clear = rect.distance(q).value - 0.5
    np.testing.assert_allclose(clear, 1.0, atol=1e-9)
    for qs, g in zip(q, view.goal, strict=True):  # on the ray from the centre through qg
        a, b = qs - rect.reference, g - rect.reference
        assert abs(a[0] * b[1] - a[1] * b[0]) < 1e-9 and a @ b > 0
