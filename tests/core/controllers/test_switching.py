"""The switching controller of Ch. 2 (§2.3), one step at a time.

Scenario-level checks (Fig. 2.9-2.11, §2.5) are in ``test_ch2_scenarios.py``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pydantic import ValidationError

from sandbox.core.controllers import get_controller
from sandbox.core.controllers.switching import controller as sw
from sandbox.core.controllers.switching.plan import escape_tangent, perp_direction
from sandbox.core.fields.potentials import attractive, repulsive
from sandbox.core.geometry import Box, Circle, Rectangle
from sandbox.core.types import RobotState
from sandbox.core.world import Limits, Obstacle, Target, World, WorldView
from sandbox.sim.engine import Simulation
from tests.engine_util import point_mass_setup

DT = 0.01


def make_view(shapes, goal, *, radius=0.5, limits=None, n=1, dt=DT) -> WorldView:
    dim = len(goal)
    world = World(
        dim=dim,
        bounds=(np.zeros(dim), np.full(dim, 45.0)),
        obstacles=tuple(Obstacle(f"o{i}", s) for i, s in enumerate(shapes)),
        targets={"goal": Target("goal", np.asarray(goal, float))},
    )
    limits = Limits(max_speed=2.0) if limits is None else limits
    return world.view(0.0, ("goal",) * n, radius=radius, sensor_range=2.0, limits=limits, dt=dt)


def field(view: WorldView, q, params=None):
    params = sw.SwitchingParams() if params is None else params
    q = np.atleast_2d(np.asarray(q, float))
    dist = view.clearance(q)
    return attractive(q, view.goal[: len(q)], params.k1), repulsive(dist, params.D, params.k2)


def rest(q) -> RobotState:
    q = np.atleast_2d(np.asarray(q, float))
    return RobotState(q, np.zeros_like(q))


# A wall x ∈ [9.5, 10.5], y ∈ [6, 14] between a robot on its west side and the goal (17, 10).
WALL = Rectangle((10, 10), (1.0, 8.0), 0.0)
GOAL = (17.0, 10.0)


def wall_minimum() -> np.ndarray:
    """The local minimum in front of WALL on y = 10: 2k1(17 − x) = k2(1/d − 1/D), d = 9 − x."""
    lo, hi = 7.6, 8.999
    for _ in range(100):
        x = 0.5 * (lo + hi)
        d = 9.0 - x
        push = 100.0 * (1.0 / d - 1.0 / 1.5)
        lo, hi = (x, hi) if 2.0 * (17.0 - x) > push else (lo, x)
    return np.array([[0.5 * (lo + hi), 10.0]])


def stage_b_memory(view, q, params, *, pa_ab=None, n=1) -> sw.SwitchingMemory:
    """A memory in stage B with the planned goal at ``q`` (as if trapped there)."""
    q = np.atleast_2d(np.asarray(q, float))
    pa, pr = field(view, q, params)
    mem = sw.init(rest(q), view, params)
    sign = 1.0 if params.direction == "ccw" else -1.0
    tangent = escape_tangent(pr.gradient, sign) if q.shape[1] == 3 else mem.tangent
    return replace(
        mem,
        stage=np.ones(n, dtype=np.int64),
        qp=q.copy(),
        level=pr.value.copy(),
        V_AB=pa.value + pr.value,
        Pa_AB=pa.value.copy() if pa_ab is None else np.full(n, pa_ab),
        switch_point=q.copy(),
        t_switch=np.zeros(n),
        tangent=tangent,
        grad=pr.gradient.copy(),
    )


def test_registered_with_thesis_defaults() -> None:
    spec = get_controller("switching")
    assert spec is sw.SPEC and spec.stage_names == ("A", "B") and spec.dims == {2, 3}
    p = sw.SwitchingParams()
    assert (p.k1, p.k2, p.D, p.xi, p.ka, p.gamma, p.sigma) == (
        1.0,
        100.0,
        1.5,
        3.16,
        6.0,
        1.0,
        0.01,
    )
    assert (p.delta, p.epsilon, p.direction, p.velocity_command) == (1.5, 0.3, "ccw", False)


def test_gains_are_validated() -> None:
    with pytest.raises(ValidationError, match="xi"):
        sw.SwitchingParams(xi=1.0, gamma=1.0)  # (2.3.3) needs ξ > γ
    with pytest.raises(ValidationError):
        sw.SwitchingParams(direction="left")
    with pytest.raises(ValidationError):
        sw.SwitchingParams(delta=0.0)
    with pytest.raises(ValidationError):
        sw.SwitchingParams(unknown=1.0)


def test_delta_bound_is_2_3_4() -> None:
    p = sw.SwitchingParams()
    # Q = [[1, 1], [1, 9.16]]: λ = (10.16 ± sqrt(10.16² − 4·8.16))/2.
    root = np.sqrt(10.16**2 - 4 * 8.16)
    ratio = np.sqrt((10.16 - root) / (10.16 + root))
    assert sw.delta_bound(p, 2.0) == pytest.approx(ratio * 0.3, rel=1e-12)
    assert sw.delta_bound(p, 2.0) == pytest.approx(0.0923, abs=1e-4)
    assert sw.delta_bound(p, 0.1) == pytest.approx(ratio * 0.1, rel=1e-12)  # min(ε, v̄r) = v̄r
    assert sw.delta_bound(p, None) == pytest.approx(ratio * 0.3, rel=1e-12)


def test_trapped_at_a_local_minimum_enters_stage_b() -> None:
    view = make_view([WALL], GOAL)
    p = sw.SwitchingParams()
    q = wall_minimum()
    state = rest(q)
    mem = sw.init(state, view, p)
    cmd, mem, tel = sw.step(state, view, 5.0, p, mem)
    assert tel.events["trapped"].tolist() == [True]
    assert tel.events["switch_AB"].tolist() == [True] and not tel.events["switch_BA"][0]
    assert tel.stage.tolist() == [1] and tel.stage_names[1] == "B"
    np.testing.assert_array_equal(tel.points["planned_goal"], q)
    np.testing.assert_array_equal(tel.points["switch_point"], q)
    pa, pr = field(view, q)
    assert tel.contours["repulsive"][0] == pytest.approx(pr.value[0])
    assert tel.lyapunov[0] == pytest.approx(pa.value[0] + pr.value[0])
    assert tel.scalars["VT"][0] == pytest.approx(0.0) and tel.scalars["tracking_error"][0] == 0.0
    assert tel.scalars["delta"][0] == 1.5
    assert tel.scalars["delta_bound"][0] == pytest.approx(sw.delta_bound(p, 2.0))
    np.testing.assert_allclose(cmd.value, 0.0)  # u1 = −ka(qr − qp) − ξv = 0 at t_AB
    # Still in stage B on the next calls: no second trapped event.
    _, _, tel2 = sw.step(state, view, 5.0 + DT, p, mem)
    assert tel2.stage.tolist() == [1] and not tel2.events["trapped"][0]


def test_not_trapped_when_moving_pushed_or_out_of_range() -> None:
    view = make_view([WALL], GOAL)
    p = sw.SwitchingParams()
    q = wall_minimum()
    cases = [
        RobotState(q, np.array([[0.0, 0.02]])),  # ‖v‖ > σ
        rest(q - np.array([[0.05, 0.0]])),  # ‖u1‖ > σ
        rest([[3.0, 10.0]]),  # outside the repelling region, Pr = 0
    ]
    for state in cases:
        _, _, tel = sw.step(state, view, 1.0, p, sw.init(state, view, p))
        assert tel.stage.tolist() == [0] and not tel.events["trapped"][0]
        assert np.isnan(tel.points["planned_goal"]).all()
        assert np.isnan(tel.contours["repulsive"]).all() and np.isnan(tel.scalars["VT"]).all()


def test_dt_comes_from_the_world_view() -> None:
    view = make_view([WALL], GOAL, dt=0.0)
    p = sw.SwitchingParams()
    q = wall_minimum()
    state = rest(q)
    mem = stage_b_memory(view, q, p)
    _, mem1, tel1 = sw.step(state, view, 7.0, p, mem)  # dt = 0: qp stays
    np.testing.assert_array_equal(tel1.points["planned_goal"], q)
    _, _, tel3 = sw.step(state, make_view([WALL], GOAL, dt=0.25), 7.25, p, mem1)
    moved = tel3.points["planned_goal"] - q
    # (2.3.3) at rest with qr = qp: ‖u2‖ = δ²·min(ξ − γ, ka·γ)/(γ(1 + ξ) + ka).
    speed = 1.5**2 * min(3.16 - 1.0, 6.0) / (1.0 * 4.16 + 6.0)
    assert np.linalg.norm(moved) == pytest.approx(speed * 0.25, rel=1e-3)
    # West of the wall ∇Pr points +x; ccw (T = +ẑ) slides qp towards −y.
    assert moved[0, 1] < 0 and abs(moved[0, 0]) < 1e-6


@pytest.mark.parametrize(("direction", "sense"), [("ccw", 1.0), ("cw", -1.0)])
def test_planned_goal_circles_a_disc_on_its_level_set_until_it_closes(direction, sense) -> None:
    """A disc of radius 2 at the origin: the level sets of Pr are circles.

    Pa_AB = 0 means (2.3.5) never stops qp, so it goes all the way round and the
    closed-curve guard stops it where it started.
    """
    disc = Circle((0.0, 0.0), 2.0)
    dt = 0.05
    view = make_view([disc], (0.0, -20.0), dt=dt)
    p = sw.SwitchingParams(delta=4.0, direction=direction)
    start = np.array([[0.0, 3.2]])  # clearance 0.7
    mem = stage_b_memory(view, start, p, pa_ab=0.0)
    angles, radii, closed_at = [], [], None
    robot = start.copy()
    for k in range(2000):
        _, mem, tel = sw.step(rest(robot), view, k * dt, p, mem)
        qp = tel.points["planned_goal"][0]
        assert tel.stage[0] == 1 and np.all(np.isfinite(qp))
        angles.append(np.arctan2(qp[1], qp[0]))
        radii.append(np.hypot(*qp))
        robot = qp[None, :].copy()  # a robot that tracks perfectly
        if tel.events["level_set_closed"][0]:
            closed_at = k
            break
    assert closed_at is not None and closed_at > 100
    np.testing.assert_allclose(radii, 3.2, atol=1e-9)  # on the level set
    turn = np.diff(np.unwrap(angles))
    assert np.all(sense * turn[1:] > 0)  # ccw: angle increases
    assert abs(np.unwrap(angles)[-1] - angles[0]) == pytest.approx(2 * np.pi, abs=0.1)
    # After closing, δ = 0 and qp stays put; the robot is held in stage B.
    _, mem, tel = sw.step(rest(robot), view, (closed_at + 1) * dt, p, mem)
    _, _, tel2 = sw.step(rest(robot), view, (closed_at + 2) * dt, p, mem)
    assert tel2.scalars["delta"][0] == 0.0 and tel2.stage[0] == 1
    np.testing.assert_array_equal(tel2.points["planned_goal"], tel.points["planned_goal"])


def test_qp_stops_when_pa_has_dropped_by_sigma() -> None:
    """(2.3.5) on a disc with the goal below it: qp slides down from the top."""
    disc = Circle((0.0, 0.0), 2.0)
    view = make_view([disc], (0.0, -20.0))
    p = sw.SwitchingParams()
    start = np.array([[0.0, 3.2]])
    pa0 = attractive(start, view.goal, 1.0).value[0]
    mem = replace(stage_b_memory(view, start, p), V_AB=np.array([-np.inf]))  # hold stage B
    robot, drops = start.copy(), []
    for k in range(400):
        _, mem, tel = sw.step(rest(robot), view, k * DT, p, mem)
        robot = tel.points["planned_goal"].copy()
        drops.append(pa0 - attractive(robot, view.goal, 1.0).value[0])
        if tel.scalars["delta"][0] == 0.0:
            break
    assert tel.scalars["delta"][0] == 0.0 and len(drops) > 3
    assert drops[-1] >= p.sigma > drops[-2]  # the first step at Pa(qp(t_AB)) − Pa(qp) ≥ σ
    _, _, tel = sw.step(rest(robot), view, (k + 1) * DT, p, mem)
    np.testing.assert_array_equal(tel.points["planned_goal"], robot)  # and it stays there


def test_3d_planned_goal_stays_in_its_escape_plane_under_a_box_face() -> None:
    box = Box((20.0, 20.0, 31.0), (10.0, 10.0, 10.0))
    view = make_view([box], (20.0, 20.0, 42.0))
    p = sw.SwitchingParams()
    start = np.array([[20.0, 20.0, 24.5]])  # under the bottom face, clearance 1.0
    mem = stage_b_memory(view, start, p)
    np.testing.assert_allclose(mem.tangent, [[0.0, 1.0, 0.0]])  # ∇Pr ∥ +z, a = x, T = ẑ × x̂
    robot = start.copy()
    for k in range(300):
        _, mem, tel = sw.step(rest(robot), view, k * DT, p, mem)
        robot = tel.points["planned_goal"].copy()
    assert robot[0, 0] < 19.5  # n⊥ = ∇Pr × T = −x
    assert robot[0, 1] == pytest.approx(20.0, abs=1e-12)  # in the plane normal to T
    assert robot[0, 2] == pytest.approx(24.5, abs=1e-9)  # flat face: the level set is a plane


def test_escape_tangent_is_a_unit_tangent() -> None:
    rng = np.random.default_rng(3)
    g = rng.normal(size=(200, 3))
    g[0] = (0.0, 0.0, 5.0)
    g[1] = 0.0
    t = escape_tangent(g, 1.0)
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", t[2:], g[2:]), 0.0, atol=1e-12)
    np.testing.assert_allclose(escape_tangent(g, -1.0), -t)
    n, ok = perp_direction(g, 1.0, t)
    assert ok[2:].all() and not ok[1]  # zero gradient: no direction, no NaN
    assert np.all(np.isfinite(n))


def test_vanishing_gradient_coasts_and_never_gives_nan() -> None:
    view = make_view([WALL], GOAL)
    p = sw.SwitchingParams()
    q = wall_minimum()
    mem = replace(stage_b_memory(view, q, p), grad=np.zeros((1, 2)))  # no direction known
    state = rest(q)
    _, mem, tel = sw.step(state, view, 0.0, p, mem)
    cmd, mem, tel = sw.step(state, view, DT, p, mem)
    assert np.all(np.isfinite(cmd.value)) and tel.stage[0] == 1
    np.testing.assert_array_equal(tel.points["planned_goal"], q)  # nothing to follow: stays


def test_a_big_random_batch_stays_finite_and_is_fast() -> None:
    """4096 robots anywhere (inside obstacles too), half of them forced into stage B."""
    shapes = [WALL, Circle((4.0, 4.0), 1.5), Rectangle((14.0, 4.0), (3.0, 1.0), 0.4)]
    n = 4096
    view = make_view(shapes, GOAL, n=n, limits=Limits(max_speed=2.0, max_accel=8.0))
    rng = np.random.default_rng(0)
    q = rng.uniform(0.0, 20.0, (n, 2))
    q[:8] = GOAL  # some at the goal
    v = rng.normal(scale=0.5, size=(n, 2))
    v[::3] = 0.0
    state = RobotState(q, v)
    p = sw.SwitchingParams()
    mem = sw.init(state, view, p)
    pa, pr = field(view, q)
    forced = rng.random(n) < 0.5
    mem = replace(
        mem,
        stage=forced.astype(np.int64),
        qp=np.where(forced[:, None], q, mem.qp),
        level=np.where(forced, pr.value, np.nan),
        V_AB=np.where(forced, pa.value + pr.value, np.nan),
        Pa_AB=np.where(forced, pa.value, np.nan),
        switch_point=np.where(forced[:, None], q, np.nan),
        grad=np.where(forced[:, None], pr.gradient, 0.0),
    )
    for k in range(5):
        cmd, mem, tel = sw.step(state, view, k * DT, p, mem)
        assert np.all(np.isfinite(cmd.value))
        assert np.all(np.linalg.norm(cmd.value, axis=1) <= 8.0 + 1e-9)  # clipped to ā
        assert np.all(np.isfinite(tel.lyapunov[np.isfinite(pr.value)]))
        assert np.all(np.isfinite(mem.qp))


def test_velocity_command_solves_the_adapter_loop() -> None:
    view = make_view([WALL], GOAL)
    p = sw.SwitchingParams(velocity_command=True)
    q = np.array([[6.0, 9.0]])
    state = RobotState(q, np.array([[0.05, 0.0]]))
    cmd, _, _ = sw.step(state, view, 0.0, p, sw.init(state, view, p))
    pa, pr = field(view, q)
    np.testing.assert_allclose(cmd.value, -(pa.gradient + pr.gradient) / (1 + 3.16))
    cmd_std, _, _ = sw.step(state, view, 0.0, sw.SwitchingParams(), sw.init(state, view, p))
    np.testing.assert_allclose(cmd_std.value, -(pa.gradient + pr.gradient) - 3.16 * state.velocity)


def test_batch_equals_robots_run_alone() -> None:
    """Robot-wise branching is by masks: a batch evolves exactly like single runs."""
    starts = [(3.0, 10.3), (3.0, 2.0)]  # trapped at the wall / goes round it
    steps = 1000

    def run(points):
        sim = Simulation(
            point_mass_setup(points, GOAL, [WALL], controller="switching"), record=False
        )
        for _ in range(steps):
            sim.step()
        return sim

    batch = run(starts)
    assert len(batch.groups) == 1
    for i, s in enumerate(starts):
        alone = run([s])
        np.testing.assert_allclose(batch.positions()[i], alone.positions()[0], atol=1e-12)
        np.testing.assert_allclose(batch.memory[0].qp[i], alone.memory[0].qp[0], atol=1e-12)
        assert batch.trapped_events[i] == alone.trapped_events[0]
    assert batch.trapped_events.tolist() == [1, 0]
    assert batch.memory[0].stage.tolist() == [1, 0]  # robot 0 is escaping at t = 10 s
