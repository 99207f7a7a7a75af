"""The engine: pfm reaches goals, collisions are events, NaN never enters."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from sandbox.core.geometry import Circle, Rectangle
from sandbox.core.types import Command
from sandbox.sim.engine import Simulation, SimulationError
from sandbox.sim.trace import summary, trace_arrays, write_trace
from tests.engine_util import point_mass_setup


def test_pfm_reaches_goal_in_open_field() -> None:
    sim = Simulation(point_mass_setup([(2, 2)], (16, 12), [], duration=40), record=False)
    sim.run()
    s = summary(sim, 0.0)
    r = s["robots"][0]
    assert r["reached_goal"] and not r["collided"]
    assert r["final_distance"] < 0.1
    assert r["max_speed"] <= 2.0 + 1e-9
    assert sim.t < 40  # stopped early: at rest at the goal


def test_pfm_goes_around_a_circle_without_collision() -> None:
    setup = point_mass_setup([(2, 3)], (18, 13.5), [Circle((10, 8.5), 2.5)], duration=60)
    sim = Simulation(setup, record=True)
    sim.run()
    r = summary(sim, 0.0)["robots"][0]
    assert r["reached_goal"] and not r["collided"]
    assert 0.0 < r["min_clearance"] < 1.5  # it did pass through the repelling region
    # V = Pa + Pr + ½‖v‖² is non-increasing for a static goal (Lemma 2.3.3).
    lyap = trace_arrays(sim)["lyapunov"][1:, 0]
    assert np.all(np.diff(lyap) <= 1e-6 * (1 + np.abs(lyap[:-1])))


def test_pfm_is_trapped_in_front_of_a_wall() -> None:
    """A flat face facing the goal direction makes a local minimum (Remark 2.2.1)."""
    wall = Rectangle((10, 10), (1.0, 8.0), 0.0)
    sim = Simulation(point_mass_setup([(3, 10)], (17, 10), [wall], duration=60), record=False)
    sim.run()
    r = summary(sim, 0.0)["robots"][0]
    assert not r["reached_goal"] and not r["collided"]
    assert r["final_distance"] > 5.0
    assert np.linalg.norm(sim.velocities()[0]) < 1e-3


def test_collision_stops_the_robot_and_is_recorded() -> None:
    # Tiny repulsion range and a huge attraction: the robot crashes into the wall.
    wall = Rectangle((10, 10), (1.0, 8.0), 0.0)
    setup = point_mass_setup([(3, 10)], (17, 10), [wall], duration=10, k1=50, k2=0.01, D=0.05)
    sim = Simulation(setup, record=False)
    sim.run()
    r = summary(sim, 0.0)["robots"][0]
    assert r["collided"] and r["collision_obstacle"] == "o0"
    assert r["collision_time"] is not None and r["collision_time"] < 10
    assert sim.positions()[0, 0] < 10 - 0.5  # stopped before the face
    before = sim.positions().copy()
    sim.step()
    assert np.array_equal(before, sim.positions())


def test_nan_command_stops_run_with_message() -> None:
    setup = point_mass_setup([(2, 2)], (16, 12), [])
    spec = setup.robots[0].controller

    def bad_step(state, world, t, params, memory):
        cmd, memory, tel = spec.step(state, world, t, params, memory)
        return Command("accel", cmd.value * np.nan), memory, tel

    robots = (replace(setup.robots[0], controller=replace(spec, step=bad_step)),)
    sim = Simulation(replace(setup, robots=robots), record=False)
    with pytest.raises(SimulationError, match="non-finite command for robot 'r0'"):
        sim.step()
    assert np.all(np.isfinite(sim.x[0]))


def test_robots_with_equal_settings_are_one_batch_and_deterministic() -> None:
    starts = [(2, 2), (2, 15), (15, 2)]
    setup = point_mass_setup(starts, (16, 12), [Circle((9, 8), 2.0)], duration=5)
    a, b = Simulation(setup, record=False), Simulation(setup, record=False)
    assert len(a.groups) == 1 and len(a.groups[0].members) == 3
    a.run()
    b.run()
    assert np.array_equal(a.positions(), b.positions())
    # Each robot in the batch moves as it would alone.
    solo = Simulation(
        point_mass_setup([starts[1]], (16, 12), [Circle((9, 8), 2.0)], duration=5), record=False
    )
    solo.run()
    np.testing.assert_allclose(solo.positions()[0], a.positions()[1], atol=1e-12)


@pytest.mark.parametrize("suffix", [".json", ".csv", ".npz"])
def test_trace_export(tmp_path, suffix: str) -> None:
    sim = Simulation(point_mass_setup([(2, 2)], (16, 12), [Circle((9, 8), 2.0)], duration=0.5))
    sim.run()
    out = tmp_path / f"trace{suffix}"
    write_trace(sim, out)
    assert out.stat().st_size > 100
    if suffix == ".npz":
        data = np.load(out)
        assert data["position"].shape == (51, 1, 2)
    elif suffix == ".csv":
        lines = out.read_text().splitlines()
        assert lines[0].startswith("t,robot,qx,qy,vx,vy")
        assert len(lines) == 52


def test_importing_core_does_not_import_viser() -> None:
    code = (
        "import sys, sandbox.core, sandbox.core.controllers, sandbox.core.geometry, "
        "sandbox.core.fields.potentials, sandbox.core.robots.models, sandbox.core.world, sandbox.core.analysis; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('viser', 'sandbox') and "
        "(m.startswith('viser') or m.startswith('sandbox.ui') or m.startswith('sandbox.sim') "
        "or m.startswith('sandbox.scenario'))]; print(bad); sys.exit(1 if bad else 0)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


def test_moving_obstacle_and_moving_target() -> None:
    from sandbox.core.motion import ConstantVelocity
    from sandbox.core.world import Obstacle, Target

    setup = point_mass_setup([(2, 10)], (2, 10), [], duration=8, k2=0.01, D=0.05)
    # A disc sweeps along y = 10 at 2 m/s and runs over the robot resting on its goal.
    disc = Obstacle("mover", Circle((12, 10), 1.0), ConstantVelocity((-2.0, 0.0)))
    world = replace(setup.world, obstacles=(disc,))
    sim = Simulation(replace(setup, world=world), record=False)
    while not sim.collided[0] and sim.t < 8:
        sim.step()
    assert sim.collided[0]
    # Clearance reaches 0 when the disc centre is R + 1 = 1.5 m away: t = (10 − 1.5)/2.
    assert sim.collision_time[0] == pytest.approx(4.25, abs=0.02)

    # A target moving at 0.2 m/s is followed with a bounded lag.
    setup = point_mass_setup([(2, 2)], (2, 2), [], duration=30)
    target = Target("goal", np.array([2.0, 2.0]), ConstantVelocity((0.2, 0.1)))
    world = replace(setup.world, targets={"goal": target})
    sim = Simulation(replace(setup, world=world), record=False)
    sim.run()
    assert sim.t == pytest.approx(30)  # a moving target never counts as done
    lag = np.linalg.norm(sim.positions()[0] - sim.goals()[0])
    # Steady state of q̈ = −2k1(q − g) − ξq̇ behind a ramp: lag = ξ‖vg‖/(2k1).
    assert lag == pytest.approx(3.16 * np.hypot(0.2, 0.1) / 2.0, rel=0.02)
