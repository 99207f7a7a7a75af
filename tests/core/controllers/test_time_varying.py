"""The Ch. 3 time-varying controller (3.2.12)–(3.2.13): its pieces and its four scenarios.

Each scenario runs once per module (``_trace`` caches it) and several tests read the
per-step arrays.  Step ``k``'s telemetry describes time ``t_k``: it is paired with the
state before that step.  The obstacle checks use shapely's rounding and distances,
independent of the controller's own geometry.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import shapely
from pydantic import ValidationError

from sandbox.core.analysis.conditions.base import ConditionInputs, check_conditions
from sandbox.core.controllers import CONTROLLERS
from sandbox.core.controllers.time_varying.controller import TimeVaryingParams, virtual_circle
from sandbox.core.controllers.time_varying.geometry import obstacle_outlines, round_shape
from sandbox.core.controllers.time_varying.law import blend, dis, f1, rate, saturate
from sandbox.core.fields.potentials import saturated_distance
from sandbox.core.geometry import Circle, Polygon, Rectangle
from sandbox.core.types import RobotState
from sandbox.core.world import Limits, World
from sandbox.scenario import load_scenario
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario, with_controller

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"
#: scenario -> (direction, the obstacles the virtual goal meets, in order)
CASES: dict[str, tuple[str, tuple[str, ...]]] = {
    "ch3_fig3_7.json": ("ccw", ("cup", "wall")),
    "ch3_fig3_9.json": ("cw", ("cup", "wall")),
    "ch3_u_cup.json": ("ccw", ("cup",)),
    "ch3_wall.json": ("cw", ("wall",)),
}
NAMES = list(CASES)
#: V1 may rise per step by at most V1_TOL·V1(t0): rounding.  The discrete law keeps
#: V1 nonincreasing (its damping acts at the step's mid-point, see the module doc);
#: without the feed-forward v̇d it rises by ≈ 4, with the damping held from the
#: step's start by ≈ 6e-5.
V1_TOL = 1e-12


@dataclass(frozen=True)
class Trace:
    """One robot's run: ``t``, ``q``, ``v`` at every step start and that step's telemetry."""

    name: str
    params: TimeVaryingParams
    radius: float
    shapes: tuple[object, ...]
    obstacle_ids: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    qd: np.ndarray
    vd: np.ndarray
    V1: np.ndarray
    stage: list[str]
    obstacle: np.ndarray
    contact: np.ndarray
    final_q: np.ndarray
    time_to_goal: float
    collided: bool
    goal: np.ndarray
    tolerance: float
    dt: float


def simulate(name: str) -> Trace:
    setup = setup_from_scenario(load_scenario(SCENARIOS / name))
    sim = Simulation(setup, record=False)
    rows: dict[str, list[np.ndarray]] = {k: [] for k in ("t", "q", "v", "qd", "vd", "V1", "o", "c")}
    stages: list[str] = []
    while not sim.done():
        rows["t"].append(np.array(sim.t))
        rows["q"].append(sim.positions()[0])
        rows["v"].append(sim.velocities()[0])
        sim.step()
        tel = sim.telemetry[0]
        assert tel is not None
        rows["qd"].append(tel.points["virtual_goal"][0])
        rows["vd"].append(np.array([tel.scalars["vd_x"][0], tel.scalars["vd_y"][0]]))
        rows["V1"].append(np.array(tel.lyapunov[0]))
        rows["o"].append(np.array(tel.scalars["obstacle"][0]))
        rows["c"].append(tel.points["contact_point"][0])
        stages.append(tel.stage_names[int(tel.stage[0])])
    robot = setup.robots[0]
    shapes, _, _ = setup.world.shapes_at(0.0)
    arr = {k: np.array(v) for k, v in rows.items()}
    return Trace(
        name=name,
        params=robot.controller_params,  # type: ignore[arg-type]
        radius=float(robot.model_params.radius),  # type: ignore[attr-defined]
        shapes=tuple(shapes),
        obstacle_ids=tuple(o.id for o in setup.world.obstacles),
        t=arr["t"],
        q=arr["q"],
        v=arr["v"],
        qd=arr["qd"],
        vd=arr["vd"],
        V1=arr["V1"],
        stage=stages,
        obstacle=arr["o"],
        contact=arr["c"],
        final_q=sim.positions()[0],
        time_to_goal=float(sim.time_to_goal[0]),
        collided=bool(sim.collided[0]),
        goal=sim.goals()[0],
        tolerance=setup.config.goal_tolerance,
        dt=setup.config.dt,
    )


_TRACES: dict[str, Trace] = {}


def trace(name: str) -> Trace:
    if name not in _TRACES:
        _TRACES[name] = simulate(name)
    return _TRACES[name]


def rounded_geometry(tr: Trace) -> list[shapely.Geometry]:
    """Ω′o by shapely: each polygon closed with rf (Definition 14), the others as they are."""
    rf = tr.params.rf
    out = []
    for s in tr.shapes:
        g = s.to_shapely()  # type: ignore[attr-defined]
        if isinstance(s, Polygon):
            g = g.union(g.buffer(rf, quad_segs=64).buffer(-rf, quad_segs=64))
        out.append(g)
    return out


def distance_to(geoms: list[shapely.Geometry], points: np.ndarray) -> np.ndarray:
    """``(K,)`` distance of each point to the union of ``geoms`` (0 inside)."""
    pts = shapely.points(points)
    return np.min([shapely.distance(pts, g) for g in geoms], axis=0)


# -- the four scenarios ---------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_reaches_the_goal_without_collision(name: str) -> None:
    tr = trace(name)
    assert not tr.collided
    assert math.isfinite(tr.time_to_goal), f"{name}: goal not reached"
    assert np.linalg.norm(tr.final_q - tr.goal) <= tr.tolerance
    assert tr.params.direction == CASES[name][0]


@pytest.mark.parametrize("name", NAMES)
def test_pfm_is_trapped_on_the_same_layout(name: str) -> None:
    setup = setup_from_scenario(load_scenario(SCENARIOS / name), duration=25.0)
    sim = Simulation(with_controller(setup, "pfm"), record=False)
    tail: list[np.ndarray] = []
    while not sim.done():
        sim.step()
        if sim.t >= 18.0:
            tail.append(sim.positions()[0])
    assert not math.isfinite(float(sim.time_to_goal[0])) and not bool(sim.collided[0])
    assert float(sim.distances_to_goal()[0]) > 10.0
    assert int(sim.trapped_events[0]) >= 1  # Definition 7: at rest off the goal
    pts = np.array(tail)
    assert np.linalg.norm(pts - pts[-1], axis=1).max() < 1e-3  # it stays there
    assert float(np.linalg.norm(sim.velocities()[0])) < 1e-3


@pytest.mark.parametrize("name", NAMES)
def test_theorem_3_2_1_collision_free_inside_the_virtual_circle(name: str) -> None:
    tr = trace(name)
    clearance = distance_to(rounded_geometry(tr), tr.q) - tr.radius
    assert clearance.min() > 0.0
    err = np.linalg.norm(tr.q - tr.qd, axis=1)
    assert err.max() < tr.params.Ds - tr.radius  # (3.2.18)
    assert err[0] == 0.0 and err.max() > 0.1  # qd(t0) = qr(t0), then the robot lags


@pytest.mark.parametrize("name", NAMES)
def test_v1_never_increases(name: str) -> None:
    tr = trace(name)
    rise = np.diff(tr.V1)
    tol = V1_TOL * tr.V1[0]
    assert rise.max() <= tol, f"V1 rose by {rise.max():.3g} at t = {tr.t[1:][rise.argmax()]}"
    # V1(t0) = ½‖vd(t0)‖² (the robot starts at rest at qd), then it decays to ~0.
    assert tr.V1[0] == pytest.approx(0.5 * np.sum(tr.vd[0] ** 2))
    assert tr.V1[0] > 1.0 and tr.V1[-1] < 1e-6
    assert tr.V1[tr.t <= 1.0][-1] < 0.5 * tr.V1[0]  # the initial lag is damped out


@pytest.mark.parametrize("name", NAMES)
def test_virtual_goal_stays_out_of_the_grown_obstacles(name: str) -> None:
    tr = trace(name)
    d = distance_to(rounded_geometry(tr), tr.qd) - tr.params.Ds  # clearance to Ω′′o
    assert d.min() > 0.5 * tr.params.D


@pytest.mark.parametrize("name", NAMES)
def test_vd_stays_within_its_bound(name: str) -> None:
    tr = trace(name)
    speed = np.linalg.norm(tr.vd, axis=1)
    assert speed.max() < tr.params.vd_max + 1e-12
    assert speed.max() > 0.99 * tr.params.vd_max  # the bound is active (the start)


@pytest.mark.parametrize("name", NAMES)
def test_phases_free_circulating_leaving_free_at_each_obstacle(name: str) -> None:
    tr = trace(name)
    blocks: list[tuple[str, int]] = []
    for k, s in enumerate(tr.stage):
        if not blocks or blocks[-1][0] != s:
            blocks.append((s, k))
    met = CASES[name][1]
    assert [b for b, _ in blocks] == ["free"] + ["circulating", "leaving", "free"] * len(met)
    # each circulation is about the expected obstacle, in order
    ids = [tr.obstacle_ids[int(tr.obstacle[k])] for s, k in blocks if s == "circulating"]
    assert ids == list(met)


@pytest.mark.parametrize("name", NAMES)
def test_circulation_sense_follows_3_2_14_or_3_2_15(name: str) -> None:
    tr = trace(name)
    circ = np.array([s == "circulating" for s in tr.stage])
    n = tr.qd[circ] - tr.contact[circ]  # outward normal at qd
    v = tr.vd[circ]
    turn = n[:, 0] * v[:, 1] - n[:, 1] * v[:, 0]
    moving = np.linalg.norm(v, axis=1) > 1e-3
    sign = 1.0 if CASES[name][0] == "ccw" else -1.0
    assert np.all(sign * turn[moving] > 0.0)
    assert moving.mean() > 0.9


# -- the pieces ----------------------------------------------------------------


def test_f1_is_the_smooth_step_of_3_2_10() -> None:
    s = np.array([-1.0, 0.0, np.nan, 1e-16, 1e-13, 1e-3, 1.0])
    out = f1(s, 1e-14, 1e14)
    assert out[:3].tolist() == [0.0, 0.0, 0.0]
    assert out[3] == pytest.approx(math.exp(-100.0))
    assert out[5] == pytest.approx(1.0) and out[6] == pytest.approx(1.0)
    assert np.all(np.diff(out[3:]) > 0.0)
    assert f1(np.array([2.0]), math.log(1.5), 1.0)[0] == pytest.approx(1.5 * math.exp(-0.5))


def test_blend_reaches_its_value_within_epsilon_after_t_delta() -> None:
    p = TimeVaryingParams()
    a0, a1 = np.array([100.0]), np.array([40.0])
    ke = rate(a1 - a0, p)  # (3.2.11)
    t_ev = np.array([2.0])
    assert blend(a0, a1, t_ev, ke, 2.0, p.f1_k1, p.f1_k2)[0] == 100.0
    late = blend(a0, a1, t_ev, ke, 2.0 + p.t_delta, p.f1_k1, p.f1_k2)[0]
    assert abs(late - 40.0) <= p.epsilon * 1.0001
    # a slow f1 (k2 = 1) shows the smooth rise of (3.2.8)
    slow = p.model_copy(update={"f1_k2": 1.0, "t_delta": 1.0})
    ke = rate(a1 - a0, slow)
    mid = blend(a0, a1, t_ev, ke, 2.05, slow.f1_k1, slow.f1_k2)[0]
    assert 40.0 < mid < 100.0
    assert (
        abs(blend(a0, a1, t_ev, ke, 3.0, slow.f1_k1, slow.f1_k2)[0] - 40.0) <= slow.epsilon * 1.001
    )
    assert blend(a0, a0, np.array([np.nan]), np.zeros(1), 5.0, 0.0, 1.0)[0] == 100.0


def test_saturation_keeps_direction_and_bounds_the_norm() -> None:
    v = np.array([[136.0, 0.0], [0.0, 0.3], [0.0, 0.0], [-3.0, 4.0]])
    out = saturate(v, 3.0)
    norms = np.linalg.norm(out, axis=1)
    assert np.all(norms <= 3.0)  # tanh rounds to 1 for large speeds
    assert norms[0] == pytest.approx(3.0)
    assert norms[1] == pytest.approx(3.0 * math.tanh(0.1)) and norms[1] < 0.3
    assert out[2].tolist() == [0.0, 0.0]
    assert np.allclose(out[3] / norms[3], [-0.6, 0.8])


def test_dis_is_the_sensor_saturation_of_3_2_3() -> None:
    x = np.array([0.0, 0.05, 0.5, 1.5, 2.9, 3.0, 7.0])
    assert np.allclose(dis(x, 3.0), saturated_distance(x, 3.0), rtol=1e-6, atol=1e-14)
    assert dis(np.array([0.03]), 3.0)[0] > 0.0  # no cancellation to 0 near the boundary


def test_obstacles_are_rounded_and_outlined() -> None:
    cup = Polygon([(0, 0), (10, 0), (10, 8), (8, 8), (8, 2), (2, 2), (2, 8), (0, 8)])
    rounded = round_shape(cup, 2.5)
    assert isinstance(rounded, Polygon) and rounded.rf == 2.5
    # the inner corner (2, 2) is filled: a point 0.5 m inside it is now inside Ω′o
    q = np.array([[2.5, 2.5]])
    assert cup.distance(q).value[0] > 0.0 > rounded.distance(q).value[0]
    disc = Circle((0, 0), 1.0)
    assert round_shape(disc, 2.5) is disc
    rings = obstacle_outlines((disc,), 2.5, {"rounded": 0.0, "grown": 1.0})
    r = np.linalg.norm(rings["grown"][0], axis=1)
    assert r.min() == pytest.approx(2.0, abs=1e-2) and r.max() == pytest.approx(2.0, abs=1e-3)


def test_virtual_circle_barrier_has_no_kink_at_qd() -> None:
    p = TimeVaryingParams()
    e = np.array([[0.0, 0.0], [1e-6, 0.0], [0.45, 0.0], [0.8999, 0.0], [0.95, 0.0]])
    value, grad, c = virtual_circle(e, 0.1, p)
    assert value[0] == 0.0 and np.allclose(grad[:2], 0.0, atol=1e-5)
    assert grad[2, 0] > 0.0 and grad[3, 0] > grad[2, 0] * 100  # pushes back toward qd
    assert math.isinf(value[4]) and c[4] < 0.0
    # a range beyond Ds − R is cut to Ds − R
    wide = p.model_copy(update={"Dv": 5.0})
    assert np.allclose(virtual_circle(e[:4], 0.1, wide)[0], value[:4])


def test_parameters_are_the_thesis_values_and_nest() -> None:
    p = TimeVaryingParams()
    assert (p.ka, p.kr, p.k, p.Ds, p.D, p.rf, p.t_delta) == (2.0, 1.0, 3.16, 1.0, 1.0, 2.5, 0.1)
    assert p.lambda1 == pytest.approx(4 / 3) and p.lambda2 == pytest.approx(5 / 6)
    assert (p.f1_k1, p.f1_k2, p.epsilon) == (1e-14, 1e14, 1e-10)
    with pytest.raises(ValidationError, match="Definition 16"):
        TimeVaryingParams(D_star=1.4)
    spec = CONTROLLERS["time_varying"]
    assert spec.stage_names == ("free", "circulating", "leaving") and spec.dims == {2}


def _world(shapes: tuple[object, ...], goal: tuple[float, float]) -> World:
    from sandbox.core.world import Obstacle, Target

    return World(
        dim=2,
        bounds=(np.zeros(2), np.full(2, 40.0)),
        obstacles=tuple(Obstacle(f"o{i}", s) for i, s in enumerate(shapes)),  # type: ignore[arg-type]
        targets={"goal": Target("goal", np.array(goal))},
    )


def test_batch_rows_match_single_robots_and_dt_zero_holds_qd() -> None:
    spec = CONTROLLERS["time_varying"]
    p = TimeVaryingParams()
    world = _world((Rectangle((10.0, 10.0), (8.0, 1.0)),), (10.0, 20.0))
    starts = np.array([[9.0, 2.0], [12.0, 3.0], [6.0, 4.0]])

    def run(q0: np.ndarray, steps: int) -> np.ndarray:
        n = q0.shape[0]
        state = RobotState(q0.copy(), np.zeros_like(q0))
        view = world.view(0.0, ("goal",) * n, radius=0.1, sensor_range=3.0, limits=Limits())
        mem = spec.init(state, view, p)
        out = []
        for k in range(steps):
            t = 0.02 * k
            view = world.view(
                t, ("goal",) * n, radius=0.1, sensor_range=3.0, limits=Limits(), dt=0.02
            )
            cmd, mem, tel = spec.step(state, view, t, p, mem)
            v = state.velocity + cmd.value * 0.02
            state = RobotState(state.position + 0.5 * (state.velocity + v) * 0.02, v)
            out.append(np.hstack([cmd.value, tel.points["virtual_goal"]]))
        return np.array(out)

    batch = run(starts, 150)
    for i in range(3):
        assert np.allclose(batch[:, i], run(starts[i : i + 1], 150)[:, 0], atol=1e-9)
    # outside a run (dt = 0) the virtual goal does not move
    state = RobotState(starts[:1].copy(), np.zeros((1, 2)))
    view = world.view(0.0, ("goal",), radius=0.1, sensor_range=3.0, limits=Limits())
    mem = spec.init(state, view, p)
    _, mem2, _ = spec.step(state, view, 0.0, p, mem)
    assert np.array_equal(mem2.qd, mem.qd)


def test_memory_is_rows_of_robots_and_follows_a_moving_obstacle() -> None:
    from sandbox.core.controllers.time_varying.geometry import Prepared
    from sandbox.core.motion import ConstantVelocity
    from sandbox.core.world import Obstacle, Target

    spec = CONTROLLERS["time_varying"]
    p = TimeVaryingParams()
    cup = Polygon([(8, 10), (9, 10), (9, 13), (11, 13), (11, 10), (12, 10), (12, 14), (8, 14)])
    world = World(
        dim=2,
        bounds=(np.zeros(2), np.full(2, 40.0)),
        obstacles=(Obstacle("cup", cup, ConstantVelocity((0.5, 0.0))),),
        targets={"goal": Target("goal", np.array([10.0, 30.0]))},
    )
    n = 3
    state = RobotState(np.array([[9.0, 2.0], [12.0, 3.0], [6.0, 4.0]]), np.zeros((3, 2)))
    view = world.view(0.0, ("goal",) * n, radius=0.1, sensor_range=3.0, limits=Limits(), dt=0.02)
    mem = spec.init(state, view, p)
    for f in dataclasses.fields(mem):
        value = getattr(mem, f.name)
        if isinstance(value, np.ndarray):
            assert value.shape[0] == n, f.name  # a batch can be cut row by row
        else:
            assert isinstance(value, Prepared), f.name  # shared by the batch
    for k in range(50):
        t = 0.02 * k
        view = world.view(t, ("goal",) * n, radius=0.1, sensor_range=3.0, limits=Limits(), dt=0.02)
        cmd, mem, _ = spec.step(state, view, t, p, mem)
        assert np.all(np.isfinite(cmd.value))
    moved = mem.obstacles.shapes[0]
    assert moved.reference == pytest.approx(cup.reference + np.array([0.49, 0.0]))
    assert moved.rf == p.rf  # rounded once, then translated
    q = np.array([[10.0, 11.0]])  # inside the rounded cup's filled corners once moved
    assert moved.distance(q).value[0] == pytest.approx(
        round_shape(cup, p.rf).distance(q - np.array([0.49, 0.0])).value[0]
    )


def test_a_start_inside_the_grown_obstacle_gives_finite_commands() -> None:
    """Theorem 3.2.1's premise fails (qd(t0) in Ω′′o): no guarantee, but no NaN either."""
    spec = CONTROLLERS["time_varying"]
    p = TimeVaryingParams()
    world = _world((Rectangle((10.0, 10.0), (8.0, 1.0)),), (10.0, 20.0))
    state = RobotState(np.array([[10.0, 9.0]]), np.zeros((1, 2)))  # 0.5 m from the wall
    view = world.view(0.0, ("goal",), radius=0.1, sensor_range=3.0, limits=Limits(), dt=0.02)
    mem = spec.init(state, view, p)
    for k in range(100):
        view = world.view(
            0.02 * k, ("goal",), radius=0.1, sensor_range=3.0, limits=Limits(), dt=0.02
        )
        cmd, mem, _ = spec.step(state, view, 0.02 * k, p, mem)
        assert np.all(np.isfinite(cmd.value)) and np.all(np.isfinite(mem.qd))
        v = state.velocity + cmd.value * 0.02
        state = RobotState(state.position + 0.5 * (state.velocity + v) * 0.02, v)
    assert np.linalg.norm(mem.vd, axis=1).max() <= p.vd_max + 1e-12


def test_conditions_of_chapter_3() -> None:
    def inputs(
        shapes: tuple[object, ...], start: tuple[float, float], **gains: float
    ) -> ConditionInputs:
        g = TimeVaryingParams().model_dump(exclude={"direction"}) | gains
        return ConditionInputs(
            controller="time_varying",
            gains=g,
            model_kind="double_integrator",
            model={"radius": 0.1, "max_speed": 4.0, "max_accel": None},
            shapes=shapes,  # type: ignore[arg-type]
            bounds=(np.zeros(2), np.full(2, 40.0)),
            goal=np.array([20.0, 35.0]),
            start=np.array(start),
        )

    def holds(inp: ConditionInputs) -> dict[str, bool]:
        return {r.id: r.holds for r in check_conditions(inp)}

    # Two bars 4 m apart: Assumption 6 (≥ 3.2 m) holds, the Ω*o (6 m) overlap.
    a, b = Rectangle((10, 10), (4, 1)), Rectangle((10, 15), (4, 1))
    h = holds(inputs((a, b), (10, 2)))
    assert h["assumption-6"] and not h["lemma-3.2.2"] and h["theorem-3.2.1"]
    assert not holds(inputs((a, b), (10, 9)))["theorem-3.2.1"]  # starts within Ds
    assert holds(inputs((a, Rectangle((10, 17.1), (4, 1))), (10, 2)))["lemma-3.2.2"]
    # Rounding counts: a cup whose inner corners rf fills is closer to its neighbour.
    cup = Polygon([(0, 0), (6, 0), (6, 6), (4, 6), (4, 2), (2, 2), (2, 6), (0, 6)])
    post = Circle((3, 6.0 + 2.0 + 0.5), 0.5)  # 2 m above the mouth, 2 m from the arm tips
    assert holds(inputs((cup, post), (20, 20), rf=0.0))["assumption-6"] is False
    gap_raw = shapely.distance(cup.to_shapely(), post.to_shapely())
    gap_round = shapely.distance(round_shape(cup, 5.0).to_shapely(), post.to_shapely())
    assert gap_round < gap_raw
    r = 0.5 * (gap_round + gap_raw) - 0.2  # r + 2R between the two gaps
    assert holds(inputs((cup, post), (20, 20), rf=0.0, r=r))["assumption-6"]
    assert not holds(inputs((cup, post), (20, 20), rf=5.0, r=r))["assumption-6"]


def test_fig_3_7_and_3_9_differ_only_in_direction() -> None:
    a = load_scenario(SCENARIOS / "ch3_fig3_7.json")
    b = load_scenario(SCENARIOS / "ch3_fig3_9.json")
    assert a.obstacles == b.obstacles and a.targets == b.targets
    ra, rb = a.robots[0], b.robots[0]
    assert ra.start == rb.start and list(ra.start.position) == [10, 5]
    assert list(a.targets[0].position) == [15, 39]
    assert (ra.controller.direction, rb.controller.direction) == ("ccw", "cw")  # type: ignore[attr-defined]
    assert ra.controller_params().model_copy(update={"direction": "cw"}) == rb.controller_params()
