"""Ch. 5's regulation variant (5.3.15) and the two readings of the speed rule inside D."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sandbox.core.controllers.polar.controller import PolarParams, init, step
from sandbox.core.geometry import Circle
from sandbox.core.robots.models import UnicycleParams, get_model
from sandbox.core.world import Limits, WorldView

V_BAR, W_BAR, KV = 0.5, 6.0, 1.0
GOAL = (5.0, 3.0)


def _view(n: int, velocity: float = 0.0) -> WorldView:
    return WorldView.of(
        (Circle((-8.0, -8.0), 0.5),), t=0.0, obstacle_velocity=np.zeros((1, 2)),
        obstacle_accel=np.zeros((1, 2)), dim=2, bounds=(np.full(2, -10.0), np.full(2, 10.0)),
        goal=np.tile(GOAL, (n, 1)), goal_velocity=np.tile((velocity, 0.0), (n, 1)),
        goal_accel=np.zeros((n, 2)), radius=0.5, sensor_range=2.0,
        limits=Limits(max_speed=V_BAR, max_turn_rate=W_BAR),
    )  # fmt: skip


def _drive(params: PolarParams, steps: int) -> tuple[np.ndarray, np.ndarray]:
    model, mp = get_model("unicycle"), UnicycleParams(max_speed=V_BAR, max_turn_rate=W_BAR)
    headings = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2])
    x = np.stack([np.zeros(4), np.zeros(4), headings, np.zeros(4)], axis=1)
    view = _view(4)
    memory = init(model.observe(mp, x), view, params)
    speeds = []
    for k in range(steps):
        cmd, memory, _ = step(model.observe(mp, x), view, k * 0.01, params, memory)
        speeds.append(cmd.value[:, 0].copy())
        x, _ = model.step(mp, x, cmd, 0.01)
    return x, np.array(speeds)


def test_regulation_reaches_a_static_goal_from_four_headings() -> None:
    # k ≤ (ω̄r − kv)/π = 1.59 (the condition after (5.3.15)); kv = 1 < ω̄r = 6
    params = PolarParams(k=1.5, regulation="on", kv=KV)
    x, speeds = _drive(params, 2500)
    rho = np.hypot(x[:, 0] - GOAL[0], x[:, 1] - GOAL[1])
    assert np.all(rho < 0.01)  # measured ≈ 1e-4 m after 25 s
    assert np.all(speeds <= V_BAR + 1e-12) and np.all(speeds >= 0.0)
    assert np.all(speeds[-1] <= KV * rho + 1e-3)  # vr = min(ρ, 1)·kv near the goal


def test_auto_regulates_only_a_static_target() -> None:
    params = PolarParams(regulation="auto", kv=KV)
    model, mp = get_model("unicycle"), UnicycleParams(max_speed=V_BAR, max_turn_rate=W_BAR)
    x = np.array([[4.8, 3.0, 0.0, 0.0]])  # ρ = 0.2 > D = 0.1
    for velocity, speed in ((0.0, KV * 0.2), (0.05, V_BAR)):
        view = _view(1, velocity)
        cmd, _, _ = step(
            model.observe(mp, x), view, 0.0, params, init(model.observe(mp, x), view, params)
        )
        assert cmd.value[0, 0] == pytest.approx(speed)


@pytest.mark.parametrize(("rule", "speed"), [("stop", 0.0), ("constant", V_BAR)])
def test_speed_inside_D_has_both_readings(rule: str, speed: float) -> None:
    params = PolarParams(inside_D=rule)  # type: ignore[arg-type]
    model, mp = get_model("unicycle"), UnicycleParams(max_speed=V_BAR, max_turn_rate=W_BAR)
    x = np.array([[4.95, 3.0, 0.0, 0.0]])  # ρ = 0.05 < D = 0.1
    view = _view(1, 0.05)
    cmd, _, _ = step(
        model.observe(mp, x), view, 0.0, params, init(model.observe(mp, x), view, params)
    )
    assert cmd.value[0, 0] == speed
