"""Robot models against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.robots.models import (
    MODELS,
    DifferentialDriveParams,
    DoubleIntegratorParams,
    DynamicUnicycleParams,
    UnicycleParams,
    heading_adapter,
    wrap_angle,
)
from sandbox.core.types import Command


@pytest.mark.parametrize("dim", [2, 3])
def test_double_integrator_constant_input_matches_closed_form(dim: int) -> None:
    spec = MODELS["double_integrator"]
    p = DoubleIntegratorParams(max_speed=None)
    q0 = np.arange(dim, dtype=float)
    v0 = np.full(dim, 0.5)
    u = np.linspace(-1, 1, dim)
    x = np.concatenate([q0, v0])[None]
    dt, steps = 0.01, 500
    for _ in range(steps):
        x, _ = spec.step(p, x, Command("accel", u[None]), dt)
    t = dt * steps
    np.testing.assert_allclose(x[0, :dim], q0 + v0 * t + 0.5 * u * t * t, atol=1e-10)
    np.testing.assert_allclose(x[0, dim:], v0 + u * t, atol=1e-10)


def test_double_integrator_saturates_speed_and_accel() -> None:
    spec = MODELS["double_integrator"]
    p = DoubleIntegratorParams(max_speed=2.0, max_accel=3.0)
    x = np.zeros((1, 4))
    for _ in range(300):
        x, applied = spec.step(p, x, Command("accel", np.array([[100.0, 0.0]])), 0.01)
        assert np.linalg.norm(applied) <= 3.0 + 1e-12
    assert np.linalg.norm(x[0, 2:]) == pytest.approx(2.0)


def test_unicycle_constant_twist_matches_closed_form_arc() -> None:
    spec = MODELS["unicycle"]
    p = UnicycleParams(max_speed=5.0, max_turn_rate=5.0)
    v, w = 1.2, 0.7
    x = np.array([[1.0, -1.0, 0.3, 0.0]])
    dt, steps = 0.01, 400
    for _ in range(steps):
        x, _ = spec.step(p, x, Command("twist", np.array([[v, w]])), dt)
    t = dt * steps
    th0 = 0.3
    xe = 1.0 + v / w * (np.sin(th0 + w * t) - np.sin(th0))
    ye = -1.0 - v / w * (np.cos(th0 + w * t) - np.cos(th0))
    assert x[0, 0] == pytest.approx(xe, abs=1e-9)
    assert x[0, 1] == pytest.approx(ye, abs=1e-9)
    assert x[0, 2] == pytest.approx(wrap_angle(np.array(th0 + w * t)), abs=1e-12)


def test_unicycle_respects_bounds() -> None:
    spec = MODELS["unicycle"]
    p = UnicycleParams(max_speed=0.2, max_turn_rate=6.0)
    x = np.zeros((1, 4))
    x1, _ = spec.step(p, x, Command("twist", np.array([[5.0, 50.0]])), 0.1)
    assert x1[0, 3] == pytest.approx(0.2)
    assert x1[0, 2] == pytest.approx(0.6)


def test_differential_drive_wheel_limits_5_3_25() -> None:
    p = DifferentialDriveParams(
        max_speed=10.0, max_turn_rate=100.0, wheel_radius=0.5, axle_length=1.0, max_wheel_speed=2.0
    )
    spec = MODELS["differential_drive"]
    x = np.zeros((1, 4))
    # v = 2 m/s needs wheel speed v/r = 4 rad/s > 2: scaled to 1 m/s.
    x1, _ = spec.step(p, x, Command("twist", np.array([[2.0, 0.0]])), 0.01)
    assert x1[0, 3] == pytest.approx(1.0)
    # Pure rotation ω = 4 rad/s needs |ωR| = dω/(2r) = 4 > 2: scaled to 2 rad/s.
    x2, _ = spec.step(p, x, Command("twist", np.array([[0.0, 4.0]])), 0.01)
    assert x2[0, 2] == pytest.approx(0.02)


def test_heading_adapter_2_5_2() -> None:
    x = np.array([[0.0, 0.0, 0.0, 0.0]])
    tw = heading_adapter(x, np.array([[0.05, 0.0]]), 0.1, None, 0.01)
    assert tw[0, 0] == pytest.approx(0.05)  # v = min(V̄, ‖u‖)
    tw = heading_adapter(x, np.array([[0.0, 0.05]]), 0.1, None, 0.01)
    assert tw[0, 1] * 0.01 == pytest.approx(np.pi / 2)  # heading atan2(u) reached in a step
    tw = heading_adapter(x, np.array([[3.0, 0.0]]), 0.1, 1.0, 0.01)
    assert tw[0, 0] == pytest.approx(0.1) and tw[0, 1] == 0.0
    # Facing away from u with a bounded turn rate: turn on the spot first.
    tw = heading_adapter(x, np.array([[-1.0, 0.1]]), 0.1, 1.0, 0.01)
    assert tw[0, 0] == 0.0 and tw[0, 1] == pytest.approx(1.0)


def test_integrating_adapter_realises_the_double_integrator_velocity() -> None:
    x = np.array([[0.0, 0.0, 0.0, 0.5]])  # moving along +x at 0.5 m/s
    tw = heading_adapter(x, np.array([[0.0, 10.0]]), 2.0, None, 0.01, "integrate")
    w = np.array([0.5, 0.1])  # v + u·dt
    assert tw[0, 0] == pytest.approx(np.linalg.norm(w))
    assert tw[0, 1] * 0.01 == pytest.approx(np.arctan2(w[1], w[0]))


def test_pfm_drives_a_unicycle_to_its_goal_through_the_adapter() -> None:
    from sandbox.core.controllers import get_controller
    from sandbox.core.world import Limits, Target, World

    spec, model = get_controller("pfm"), MODELS["unicycle"]
    p = UnicycleParams(max_speed=1.0, max_turn_rate=3.0)
    world = World(2, (np.zeros(2), np.full(2, 10.0)), (), {"g": Target("g", np.array([8.0, 6.0]))})
    x = np.array([[1.0, 1.0, np.pi, 0.0]])  # facing away from the goal
    gains = spec.params()
    mem = spec.init(
        model.observe(p, x),
        world.view(0, ("g",), radius=0.5, sensor_range=2, limits=Limits()),
        gains,
    )
    for k in range(3000):
        view = world.view(k * 0.01, ("g",), radius=0.5, sensor_range=2, limits=Limits(1.0))
        cmd, mem, _ = spec.step(model.observe(p, x), view, k * 0.01, gains, mem)
        x, _ = model.step(p, x, cmd, 0.01)
    assert np.linalg.norm(x[0, :2] - [8.0, 6.0]) < 0.05
    assert abs(x[0, 3]) < 0.05


def test_dynamic_unicycle_compensator_is_a_double_integrator() -> None:
    """(4.4.2) turns (F, ω) into an acceleration: small steps track q̈ = u."""
    spec = MODELS["dynamic_unicycle"]
    p = DynamicUnicycleParams(max_speed=50.0, min_speed=0.1)
    x = np.array([[0.0, 0.0, 0.0, 1.0]])
    u = np.array([[0.3, 0.4]])
    dt, steps = 0.001, 2000
    for _ in range(steps):
        x, _ = spec.step(p, x, Command("accel", u), dt)
    t = dt * steps
    vel = x[0, 3] * np.array([np.cos(x[0, 2]), np.sin(x[0, 2])])
    np.testing.assert_allclose(vel, np.array([1.0, 0.0]) + u[0] * t, atol=5e-3)
    np.testing.assert_allclose(x[0, :2], np.array([t, 0.0]) + 0.5 * u[0] * t * t, atol=5e-3)


def test_dynamic_unicycle_keeps_min_speed() -> None:
    spec = MODELS["dynamic_unicycle"]
    p = DynamicUnicycleParams(min_speed=0.1)
    x = np.array([[0.0, 0.0, 0.0, 0.2]])
    for _ in range(200):
        x, _ = spec.step(p, x, Command("accel", np.array([[-5.0, 0.0]])), 0.01)
        assert x[0, 3] >= 0.1 - 1e-12
