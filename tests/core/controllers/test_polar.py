"""The Ch. 5 polar-coordinate controller (5.3.1)/(5.3.16) and its scenarios."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sandbox.core.controllers import get_controller
from sandbox.core.controllers.polar.controller import PolarMemory, PolarParams, init, saturate, step
from sandbox.core.geometry import Circle, Rectangle
from sandbox.core.motion import ConstantVelocity
from sandbox.core.robots.models import UnicycleParams, get_model, wrap_angle
from sandbox.core.types import RobotState
from sandbox.core.world import Limits, Obstacle, Target, World
from sandbox.scenario import load_scenario
from sandbox.sim.engine import Simulation
from sandbox.sim.stats import RunStats
from tests.runs import ScenarioRuns

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"
V_BAR, W_BAR = 0.2, 6.0
LIMITS = Limits(max_speed=V_BAR, max_turn_rate=W_BAR)


Trace = dict[str, np.ndarray]


def traced(runs: ScenarioRuns, name: str, steps: int | None = None) -> Trace:
    """Robot 0's trace of the session's run (tests/runs.py) over its first ``steps``."""
    run = runs[name]
    assert run.trace is not None
    steps = run.finish().steps if steps is None else steps
    tr = run.trace.arrays(steps)
    assert len(tr["t"]) == steps
    tr["rho"] = tr.pop("rho_rg")
    tr["avoid"] = tr.pop("stage") == 1
    return tr


@pytest.fixture(scope="module")
def fig5_5(runs: ScenarioRuns) -> tuple[Simulation, Trace]:
    name = "ch5_fig5_5_detour"
    return runs[name].finish(), traced(runs, name)


@pytest.fixture(scope="module")
def fig5_6(runs: ScenarioRuns) -> tuple[RunStats, Trace]:
    # 280 of the 400 s: both obstacles on the target's path are passed by then
    # (the third, (25, 20), lies 3.5 m off it and never triggers avoidance).
    # The statistics and trace are those of a 280-s run: the first steps of the 400-s one.
    name = "ch5_fig5_6_sine_target"
    steps, stats = runs[name].at(280.0)
    return stats, traced(runs, name, steps)


def test_registered_with_thesis_defaults() -> None:
    spec = get_controller("polar")
    assert spec.output == "twist" and spec.dims == frozenset({2})
    assert spec.stage_names == ("tracking", "avoidance")
    p = PolarParams()
    assert (p.k, p.ko, p.D, p.Do) == (3 * math.pi, 3 * math.pi, 0.1, 1.0)
    # the gain names the Ch. 5 theorem conditions read
    assert {"k", "ko", "D", "Do"} <= set(PolarParams.model_fields)
    with pytest.raises(ValueError):
        PolarParams(k=-1.0)
    assert spec.incompatibility("double_integrator", frozenset({"accel"}), 2) is not None
    assert np.array_equal(saturate(np.array([-9.0, 0.5, 7.0]), 6.0), [-6.0, 0.5, 6.0])


def _world(obstacles=(), goal=(50.0, 0.0), goal_motion=None) -> World:
    target = Target("goal", np.array(goal, float))
    if goal_motion is not None:
        target = Target("goal", np.array(goal, float), goal_motion)
    return World(
        dim=2,
        bounds=(np.array([-60.0, -60.0]), np.array([60.0, 60.0])),
        obstacles=tuple(obstacles),
        targets={"goal": target},
    )


def _view(world: World, n: int, t: float = 0.0):
    return world.view(t, ("goal",) * n, radius=1.0, sensor_range=2.0, limits=LIMITS)


def test_single_step_matches_the_formulas() -> None:
    """Batch of 3: tracking far, stopped within D, avoiding a moving circle."""
    world = _world(
        [Obstacle("o", Circle((0.0, 10.0), 1.0), ConstantVelocity((0.1, 0.0)))],
        goal=(20.0, 0.0),
        goal_motion=ConstantVelocity((0.0, 0.05)),
    )
    q = np.array([[0.0, 0.0], [19.95, 0.0], [0.0, 7.5]])
    th = np.array([0.3, 1.0, 0.0])
    state = RobotState(q, V_BAR * np.stack([np.cos(th), np.sin(th)], 1), th)
    params = PolarParams()
    view = _view(world, 3)
    cmd, _, tel = step(state, view, 0.0, params, init(state, view, params))
    v, w = cmd.value.T
    assert list(tel.stage) == [0, 0, 1]
    assert np.allclose(v, [V_BAR, 0.0, V_BAR])
    # robot 0: φrg = 0, ρ = 20; φ̇rg = (−v̄ sin θ + vg sin(π/2))/ρ (5.2.6)
    phidot = (-V_BAR * math.sin(0.3) + 0.05) / 20.0
    assert w[0] == pytest.approx(max(-W_BAR, -params.k * 0.3 + phidot))
    # robot 2: φoir = −π/2 (obstacle above), ρoir = 2.5 centre distance (5.2.7)
    phi = -math.pi / 2
    phidot_o = (-0.1 * math.sin(0.0 - phi) + V_BAR * math.sin(0.0 - phi)) / 2.5
    assert tel.scalars["phi_dot"][2] == pytest.approx(phidot_o)
    assert w[2] == pytest.approx(np.clip(-params.ko * (0.0 - phi) + phidot_o, -W_BAR, W_BAR))
    assert tel.scalars["clearance"][2] == pytest.approx(0.5)
    assert tel.events["avoidance_entered"].tolist() == [False, False, False]  # first call
    _, _, tel2 = step(
        state,
        view,
        0.01,
        params,
        PolarMemory(np.array([0, 0, 0]), *np.zeros((2, 3), dtype=np.int64)),
    )
    assert tel2.events["avoidance_entered"].tolist() == [False, False, True]
    assert np.allclose(tel.lyapunov, 0.5 * tel.scalars["phi_error"] ** 2)


def test_flat_edge_has_no_line_of_sight_rate() -> None:
    """Along a polygon face the normal does not turn: φ̇oir = 0; out of range: tracking."""
    world = _world([Obstacle("r", Rectangle((0.0, 0.0), (10.0, 2.0)))])
    q = np.array([[0.0, 2.5], [0.0, 5.0]])  # clearance 0.5 (avoid), 3 (out of range)
    th = np.array([0.0, 0.0])
    state = RobotState(q, V_BAR * np.stack([np.cos(th), np.sin(th)], 1), th)
    params = PolarParams()
    view = _view(world, 2)
    cmd, _, tel = step(state, view, 0.0, params, init(state, view, params))
    assert list(tel.stage) == [1, 0]
    assert tel.scalars["phi_dot"][0] == pytest.approx(0.0, abs=1e-12)
    assert cmd.value[0, 1] == pytest.approx(min(W_BAR, -params.ko * (0.0 - math.pi / 2)))


def test_heading_error_converges_exponentially() -> None:
    """Unsaturated tracking of a far static target: Φ(t) = Φ0·e^{−kt} (5.3.8)."""
    model = get_model("unicycle")
    mp = UnicycleParams(radius=1.0, max_speed=V_BAR, max_turn_rate=W_BAR)
    world = _world(goal=(1000.0, 0.0))
    params = PolarParams()
    dt, phi0 = 0.001, 0.5  # k·Φ0 = 4.7 < ω̄r: never saturated
    x = np.array([[0.0, 0.0, phi0, V_BAR]])
    state = model.observe(mp, x)
    mem = init(state, _view(world, 1), params)
    errs = []
    for i in range(500):
        state = model.observe(mp, x)
        cmd, mem, tel = step(state, _view(world, 1, i * dt), i * dt, params, mem)
        assert abs(cmd.value[0, 1]) < W_BAR
        errs.append(float(tel.scalars["phi_error"][0]))
        x, _ = model.step(mp, x, cmd, dt)
    t = np.arange(500) * dt
    expected = phi0 * np.exp(-params.k * t)
    # the zero-order hold makes it (1 − k·dt)^n: 2 % below e^{−kt} after 500 steps
    assert np.allclose(errs, expected, rtol=0.025, atol=1e-5)
    discrete = phi0 * (1.0 - params.k * dt) ** np.arange(500)
    assert np.allclose(errs, discrete, rtol=1e-3, atol=1e-6)
    assert errs[-1] < 0.01 * phi0  # after 0.5 s: e^{−4.7} ≈ 0.009


def test_fig5_5_detour_then_convergence(fig5_5) -> None:
    fig5_5, tr = fig5_5
    assert not fig5_5.collided[0]
    assert fig5_5.min_clearance[0] > 0.9  # avoidance holds it near Do = 1
    assert fig5_5.distances_to_goal()[0] <= 0.15  # stops within D = 0.1 (+ one step)
    assert tr["rho"][-1] <= 0.1 + V_BAR * 0.01
    straight = math.hypot(25.0, 25.0)
    assert fig5_5.path_length[0] > straight + 1.0  # measured ≈ 37.3 m vs 35.4 m
    p = tr["p"]
    off_line = np.abs(p[:, 1] - p[:, 0]) / math.sqrt(2)
    assert off_line.max() > 2.0  # passes the obstacle ≥ Rr + Rio away from the line
    assert tr["avoid"].any() and not tr["avoid"][-1]
    assert tr["avoid"].sum() * 0.01 < 40.0  # one pass along the boundary: 33.7 s
    assert fig5_5.time_to_goal[0] < 190.0  # measured 186.23 s (thesis's rule: 189.09 s)


def test_fig5_6_catches_and_follows_the_sine_target(fig5_6) -> None:
    fig5_6, tr = fig5_6
    t, rho = tr["t"], tr["rho"]
    assert not fig5_6.collided[0]
    # boundary following holds it near Do = 1; it dips (≈ 0.79 m) while it circles
    # a target that is itself inside the band
    assert fig5_6.min_clearance[0] > 0.75
    late = t >= 150.0
    assert rho[late].max() < 3.5  # the detour round (15, 15): measured ≈ 3.1 m
    tracking = late & ~tr["avoid"]
    assert np.median(rho[tracking]) < 0.11  # waits at D = 0.1 m behind the target
    assert rho[t >= 275.0].max() < 0.2
    assert tr["avoid"][(t > 30) & (t < 100)].any()  # the obstacle at (4, 4)
    assert tr["avoid"][(t > 200) & (t < 280)].any()  # the obstacle at (15, 15)


@pytest.mark.parametrize("fixture", ["fig5_5", "fig5_6"])
def test_commands_respect_the_saturation(fixture: str, request: pytest.FixtureRequest) -> None:
    sim, tr = request.getfixturevalue(fixture)
    cmd = tr["cmd"]
    assert np.all(cmd[:, 0] >= 0.0) and np.all(cmd[:, 0] <= V_BAR)
    assert np.all(np.abs(cmd[:, 1]) <= W_BAR)
    assert sim.max_speed[0] <= V_BAR + 1e-9
    speed = np.linalg.norm(tr["v"], axis=1)
    assert speed.max() <= V_BAR + 1e-9


def test_scenarios_load() -> None:
    for path in sorted(SCENARIOS.glob("ch5_*.json")):
        s = load_scenario(path)
        assert s.robots[0].controller.kind == "polar"
    s = load_scenario(SCENARIOS / "ch5_fig5_7_moving_obstacles.json")
    assert len(s.obstacles) == 6  # Fig. 5.6's three static ones and three movers
    assert s.sim.duration == 400.0


def test_wrap_is_phi() -> None:
    assert wrap_angle(np.array([math.pi]))[0] == pytest.approx(math.pi)
    assert wrap_angle(np.array([-math.pi]))[0] == pytest.approx(math.pi)
