"""The engine's compiled bookkeeping gives the numpy reference's numbers, bit for bit.

:func:`sandbox.core.robots.models_compiled.di_step`, :func:`~sandbox.core.robots.models_compiled.point_flags`
and :func:`sandbox.sim.stats_compiled.account` replace ≈ 40 small numpy calls per step;
a run with every kernel compiled must equal the run with every kernel as numpy in
its states and in every statistic, for each kind of robot model.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sandbox.core.compiled import AVAILABLE, forced
from sandbox.core.robots.limits import StepUsage
from sandbox.core.types import RobotState
from sandbox.scenario import load_scenario
from sandbox.sim import stats_compiled
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario
from sandbox.sim.stats import RunStats
from sandbox.sim.stats_compiled import account

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="numba is not installed")

_STATS = (
    "collided", "collision_time", "time_to_goal", "min_clearance", "path_length",
    "max_speed", "max_accel", "trapped_events", "inside_since", "max_turn_rate",
    "max_wheel_speed", "limit_steps",
)  # fmt: skip


def _run(name: str, steps: int, on: bool) -> Simulation:
    setup = setup_from_scenario(load_scenario(SCENARIOS / name))
    with forced(on):
        sim = Simulation(setup, record=False)
        for _ in range(steps):
            sim.step()
        sim.telemetry  # noqa: B018 - merged while the path is still chosen
    return sim


@pytest.mark.parametrize(
    ("name", "steps"),
    [
        ("round_obstacle.json", 400),  # pfm, double integrator
        ("ch2_escape_2d.json", 300),  # switching, three robots, accel bound
        ("ch4_fig4_7_static.json", 300),  # dynamic unicycle with wheels
        ("ch5_fig5_6_sine_target.json", 300),  # polar, unicycle-type model
    ],
)
def test_compiled_run_is_the_numpy_run(name: str, steps: int) -> None:
    fast, ref = _run(name, steps, True), _run(name, steps, False)
    for a, b in zip(fast.x, ref.x, strict=True):
        assert np.array_equal(a, b)
    for field in _STATS:
        np.testing.assert_array_equal(getattr(fast.stats, field), getattr(ref.stats, field))
    assert fast.stats.path_length.min() > 0.0
    for a, b in zip(fast.telemetry, ref.telemetry, strict=True):
        assert a is not None and b is not None
        assert a.scalars.keys() == b.scalars.keys()
        for k in a.scalars:
            np.testing.assert_array_equal(a.scalars[k], b.scalars[k])
        np.testing.assert_array_equal(a.lyapunov, b.lyapunov)
        assert a.events.keys() == b.events.keys()
        for k in a.events:
            np.testing.assert_array_equal(a.events[k], b.events[k])


def test_account_matches_the_numpy_methods_on_edge_values() -> None:
    """NaN peaks (``np.maximum`` propagates, ``np.fmax`` ignores), frozen rows,
    traps, flags, and a batch that is a subset of the robots."""
    rng = np.random.default_rng(5)
    n = 7
    idx = np.array([6, 0, 3, 2])
    k = idx.size
    before = RobotState(rng.normal(size=(k, 3)), rng.normal(size=(k, 3)))
    after = RobotState(rng.normal(size=(k, 3)), rng.normal(size=(k, 3)))
    applied = rng.normal(size=(k, 3))
    frozen = np.array([False, True, False, False])
    trapped = np.array([True, True, False, True])
    turn = np.array([np.nan, 2.0, 0.5, np.nan])
    wheel = np.array([1.0, np.nan, np.nan, 3.0])
    used = StepUsage(turn, wheel, rng.uniform(size=(k, 4)) < 0.5)

    def fresh() -> RunStats:
        s = RunStats.empty(n)
        s.max_speed[3] = np.nan
        s.max_turn_rate[:] = rng.uniform(size=n)
        s.max_turn_rate[0] = np.nan
        return s

    ref, fast = fresh(), fresh()
    fast.max_turn_rate[:] = ref.max_turn_rate
    for s_ in (ref, fast):
        s_.path_length[:] = 1.0
    ref.after_step(idx, before, after, applied, frozen, trapped)
    ref.after_usage(idx, used)
    account(
        idx, before.position, after.position, after.velocity, applied, frozen, trapped,
        turn, wheel, used.active, fast.path_length, fast.max_speed, fast.max_accel,
        fast.trapped_events, fast.max_turn_rate, fast.max_wheel_speed, fast.limit_steps,
    )  # fmt: skip
    for field in _STATS:
        np.testing.assert_array_equal(getattr(fast, field), getattr(ref, field))
    assert np.isnan(fast.max_speed[3]) and fast.trapped_events.sum() == 2


def test_arrive_matches_reach_through_stays_and_departures() -> None:
    """Robots with and without a dwell enter, leave and re-enter tolerance."""
    rng = np.random.default_rng(11)
    n, tol, dt = 6, 0.5, 0.25
    dwell = np.array([0.0, 0.0, 1.0, 1.0, 2.0, 0.5])
    static = np.array([True, False, True, False, True, True])
    ref, fast = RunStats.empty(n, dwell), RunStats.empty(n, dwell)
    goal = np.zeros((n, 2))
    entered = 0
    for step in range(80):
        t = step * dt
        pos = rng.normal(scale=0.45, size=(n, 2))
        vel = rng.normal(scale=0.4, size=(n, 2))
        near = np.sqrt(np.add.reduce((pos - goal) ** 2, axis=1)) <= tol
        entered += int(near.sum())
        ref.reach(near, t)
        want = near & (np.sqrt(np.add.reduce(vel * vel, axis=1)) <= tol) & static
        resting = stats_compiled.arrive(
            pos, vel, goal, tol, static, fast.collided, fast.dwell, fast.time_to_goal,
            fast.inside_since, fast.armed, t,
        )  # fmt: skip
        np.testing.assert_array_equal(resting, want & ~fast.collided)
        for field in ("time_to_goal", "inside_since", "armed"):
            np.testing.assert_array_equal(getattr(fast, field), getattr(ref, field))
    assert entered > 50 and np.isfinite(ref.time_to_goal).sum() >= 4


@pytest.mark.parametrize("dim", [2, 3])
def test_compiled_pfm_step_is_the_numpy_step(dim: int) -> None:
    """(2.1.6) and Definition 7 on random batches: near rest, in and out of the
    repelling regions, with and without last step's trapped flags."""
    from sandbox.core.controllers import get_controller
    from sandbox.core.geometry import Circle, Sphere
    from sandbox.core.world import Limits, WorldView

    spec = get_controller("pfm")
    rng = np.random.default_rng(11)
    n = 64
    shapes = (
        [Circle((3.0, 3.0), 1.0), Circle((6.0, 2.0), 0.5)]
        if dim == 2
        else [Sphere((3.0, 3.0, 3.0), 1.0), Sphere((6.0, 2.0, 3.0), 0.5)]
    )
    q = rng.uniform(0.0, 8.0, (n, dim))
    v = rng.normal(size=(n, dim)) * 10.0 ** rng.uniform(-3.0, 0.5, (n, 1))
    view = WorldView.of(
        shapes, t=0.0, dim=dim, bounds=(np.zeros(dim), np.full(dim, 8.0)),
        goal=np.full((n, dim), 4.0), goal_velocity=np.zeros((n, dim)),
        goal_accel=np.zeros((n, dim)), obstacle_velocity=np.zeros((2, dim)),
        obstacle_accel=np.zeros((2, dim)), radius=0.3, sensor_range=2.0, limits=Limits(2.0),
    )  # fmt: skip
    params = spec.params(sigma=5.0, k1=0.01)
    memory = type(spec.init(RobotState(q, v), view, params))(rng.uniform(size=n) < 0.5)
    out = {}
    for on in (True, False):
        with forced(on):
            cmd, mem, tel = spec.step(RobotState(q, v), view, 0.0, params, memory)
        out[on] = [cmd.value, mem.trapped, tel.lyapunov, *tel.scalars.values()]
        out[on] += [*tel.events.values(), tel.stage]
    for a, b in zip(out[True], out[False], strict=True):
        np.testing.assert_array_equal(a, b)
    trapped = out[True][1]
    assert 0 < trapped.sum() < n  # both answers occur


def test_clearance_kernels_match_numpy_on_edge_values() -> None:
    """The engine's collision bookkeeping: NaN rows propagate as ``np.minimum``
    does, frozen robots never count as hits, and only ``idx``'s rows move."""
    rng = np.random.default_rng(8)
    value = rng.uniform(-0.5, 3.0, (6, 5))
    value[2, 3] = np.nan
    radius = 0.4
    nearest = np.empty(6)
    ref = value - radius
    stats_compiled.clearances(value, radius, nearest)
    np.testing.assert_array_equal(value, ref)
    np.testing.assert_array_equal(nearest, np.minimum.reduce(ref, axis=1))
    idx = np.array([5, 0, 3, 1, 7, 2])
    frozen = np.array([False, True, False, False, True, False])
    low = rng.uniform(-0.2, 1.0, 8)
    low[7] = np.nan
    expect = low.copy()
    expect[idx] = np.minimum(low[idx], nearest)
    hit = np.empty(6, dtype=bool)
    touched = stats_compiled.record_clearance(nearest, idx, frozen, low, hit)
    np.testing.assert_array_equal(low, expect)
    np.testing.assert_array_equal(hit, (nearest <= 0.0) & ~frozen)
    assert touched == bool(hit.any()) and 0 < hit.sum() < 6
