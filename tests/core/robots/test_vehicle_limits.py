"""Every model enforces its own limits at every step (issue #12, item 2)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sandbox.cli.main import main
from sandbox.core.robots.limits import LIMIT_NAMES
from sandbox.core.robots.models import DifferentialDriveParams, DynamicUnicycleParams, get_model
from sandbox.core.types import Command

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"
R, L, BIG = 0.6, 1.821, 50 / 3  # §4.4.2


def _wheels(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    return (np.abs(v) + 0.5 * L * np.abs(w)) / R


def test_dynamic_unicycle_respects_wheels_turn_rate_and_accel() -> None:
    spec = get_model("dynamic_unicycle")
    p = DynamicUnicycleParams(
        radius=1.0, max_speed=3.0, max_turn_rate=8.0, max_accel=50.0, min_speed=0.1,
        wheel_radius=R, axle_length=L, max_wheel_speed=BIG,
    )  # fmt: skip
    rng = np.random.default_rng(0)
    x = np.tile([0.0, 0.0, 0.0, 1.0], (64, 1))
    dt = 0.01
    hit = np.zeros(len(LIMIT_NAMES), dtype=int)
    for _ in range(150):
        u = rng.normal(scale=800.0, size=(64, 2))  # ‖u‖ of Figs 4.7/4.8's peaks
        x_new, applied = spec.step(p, x, Command("accel", u), dt)
        used = spec.usage(p, x, x_new, applied, dt)
        w = np.abs(np.angle(np.exp(1j * (x_new[:, 2] - x[:, 2])))) / dt
        assert np.all(w <= 8.0 * (1 + 1e-9))
        assert np.allclose(used.turn_rate, w)
        for V in (x[:, 3], x_new[:, 3]):
            assert np.all(_wheels(V, w) <= BIG * (1 + 1e-9))
        assert np.all((x_new[:, 3] >= 0.1 - 1e-12) & (x_new[:, 3] <= 3.0 + 1e-12))
        assert np.all(np.linalg.norm(applied, axis=1) <= 50.0 * (1 + 1e-9))
        hit += used.active.sum(axis=0)
        x = x_new
    assert hit[LIMIT_NAMES.index("wheel_speed")] > 0 and hit[LIMIT_NAMES.index("accel")] > 0


def test_compensator_keeps_the_direction_of_u_when_turn_limited() -> None:
    spec = get_model("dynamic_unicycle")
    p = DynamicUnicycleParams(max_speed=3.0, max_turn_rate=1.0, min_speed=0.1)
    x = np.array([[0.0, 0.0, 0.0, 2.0]])
    u = np.array([[3.0, 4.0]])  # ω = 4/2 = 2 rad/s > 1: u is halved
    _, applied = spec.step(p, x, Command("accel", u), 0.01)
    assert np.allclose(applied, 0.5 * u)


def test_differential_drive_bounds_acceleration_and_wheels() -> None:
    spec = get_model("differential_drive")
    p = DifferentialDriveParams(max_speed=2.0, max_turn_rate=20.0, max_accel=1.0)
    x = np.array([[0.0, 0.0, 0.0, 0.0]])
    dt = 0.01
    for k in range(200):
        w = 20.0 if k % 2 else -20.0
        x_new, _ = spec.step(p, x, Command("twist", np.array([[2.0, w]])), dt)
        assert abs(x_new[0, 3] - x[0, 3]) <= 1.0 * dt * (1 + 1e-9)
        used = spec.usage(p, x, x_new, np.zeros((1, 2)), dt)
        assert used.wheel_speed[0] <= p.max_wheel_speed * (1 + 1e-9)
        x = x_new


def test_run_json_reports_turn_rate_wheel_speed_and_limit_steps(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert (
        main(["run", str(SCENARIOS / "ch4_fig4_7_static.json"), "--duration", "1", "--json"]) == 0
    )
    robot = json.loads(capsys.readouterr().out)["robots"][0]
    assert {"max_speed", "max_accel", "max_turn_rate", "max_wheel_speed"} <= set(robot)
    assert 0 < robot["max_wheel_speed"] <= BIG * (1 + 1e-9)
    assert robot["max_turn_rate"] >= 0
    assert set(robot["limit_steps"]) == set(LIMIT_NAMES)
    assert main(["run", str(SCENARIOS / "open_field.json"), "--duration", "1", "--json"]) == 0
    point = json.loads(capsys.readouterr().out)["robots"][0]
    assert point["max_turn_rate"] is None and point["max_wheel_speed"] is None


def test_trace_records_when_a_limit_was_active() -> None:
    from sandbox.scenario import load_scenario
    from sandbox.sim.engine import Simulation
    from sandbox.sim.setup import setup_from_scenario

    setup = setup_from_scenario(load_scenario(SCENARIOS / "ch4_fig4_7_static.json"), duration=1.0)
    sim = Simulation(setup)
    sim.run()
    rows = [row["telemetry"][0] for row in sim.history[1:]]  # type: ignore[index]
    masks = np.array([row["limits_active"] for row in rows])
    wheel_bit = 2 ** LIMIT_NAMES.index("wheel_speed")
    at_wheel = (masks.astype(int) & wheel_bit) > 0
    assert at_wheel.sum() == sim.stats.limit_steps[0, LIMIT_NAMES.index("wheel_speed")]
    assert max(row["wheel_speed"] for row in rows) <= BIG * (1 + 1e-9)
