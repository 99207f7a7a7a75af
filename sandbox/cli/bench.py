"""``reactive-sandbox bench``: throughput figures, each beside a reference measured
in the same run, so the ratios mean something on any machine.

Never asserted in tests (wall-clock times depend on the machine).  Sections:

- ``engine``: one pfm robot among 1, 10 and 50 circles and polygons, the engine
  against the plain-numpy loop of :mod:`sandbox.sim.reference` (same law, same
  integrator), with the largest difference of their paths;
- ``switching``: ``ch2_escape_2d`` under its switching law against the reference
  loop running pfm on the same scene (the issue's 0.3× goal), from the start
  (stage A) and ``switching_stage_b`` from the first moment all three robots are
  in stage B (the planned goals sliding along their level sets);
- ``batch``: 4096 robots in one batch on ``round_obstacle``, robot-obstacle-steps/s
  and the ratio per robot-step to the single-robot engine;
- ``stationary``: the stationary points of ``ch2_escape_2d`` (kink search
  included) against one 200 × 200 evaluation of the same field;
- ``basin``: a 64 × 64 basin map of 2,000 steps on the default scenario under pfm;
- ``field``: the browser's field + level curves, 200 × 200 grid, 10 polygons.

Times are the best of a few repetitions (CPU time of this process), so other
load on the machine inflates them less.  ``--quick`` shrinks every section.  The
browser session's frame rate and drag latency need Chromium:
``python -m benchmarks.browser``.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from sandbox.core.compiled import numba_enabled
from sandbox.scenario import load_scenario
from sandbox.scenario.catalog import builtin_dir, default_scenario_path
from sandbox.sim.engine import Setup, Simulation
from sandbox.sim.setup import setup_from_scenario, with_controller

__all__ = ["bench", "engine_rate"]


def _best(fn: Callable[[], object], repeats: int) -> float:
    """Smallest CPU time of ``repeats`` calls of ``fn`` (s)."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return max(min(times), 1e-9)


def engine_rate(setup: Setup, steps: int, repeats: int = 1) -> float:
    """Robot-steps per second of ``steps`` engine steps (no recording)."""

    def run() -> None:
        sim = Simulation(setup, record=False)
        for _ in range(steps):
            sim.step()

    return len(setup.robots) * steps / _best(run, repeats)


def _stage_b_section(setup: Setup, steps: int, repeats: int) -> dict[str, Any]:
    """``steps`` engine steps from the first moment every robot is in stage B."""
    from sandbox.sim.reference import reference_scene, run_reference

    sim = Simulation(setup, record=False)
    while sim.steps < 5000:
        sim.step()
        tel = sim.telemetry[0]
        if tel is not None and bool((tel.stage == 1).all()):
            break
    snap = sim.snapshot()
    start_t = sim.t

    def run() -> None:
        sim.restore(snap)
        for _ in range(steps):
            sim.step()

    n = len(setup.robots)
    rate = n * steps / _best(run, repeats)
    ref = reference_scene(with_controller(setup, "pfm"))
    ref_rate = n * steps / _best(lambda: run_reference(ref, steps), repeats)
    return {
        "scenario": "ch2_escape_2d",
        "from_t_s": round(start_t, 2),
        "robots_in_stage_b": n,
        "engine_robot_steps_per_s": round(rate),
        "reference_robot_steps_per_s": round(ref_rate),
        "ratio": round(rate / ref_rate, 2),
    }


def bench_scene(count: int, shape: str) -> Setup:
    """One pfm robot crossing a 50 m square with ``count`` circles or hexagons."""
    from sandbox.core.controllers import get_controller
    from sandbox.core.geometry import Circle, Polygon
    from sandbox.core.robots.models import get_model
    from sandbox.core.world import Obstacle, Target, World
    from sandbox.sim.engine import RobotSetup, SimConfig

    rng = np.random.default_rng(0)
    hexagon = np.linspace(0.0, 2.0 * np.pi, 7)[:-1] + 0.3
    obstacles = []
    for i in range(count):
        c = np.array([5.0 + (i % 7) * 6.0, 8.0 + (i // 7) * 6.0]) + rng.uniform(-1, 1, 2)
        s = (
            Circle((float(c[0]), float(c[1])), 1.0)
            if shape == "circle"
            else Polygon(tuple((c[0] + np.cos(a), c[1] + np.sin(a)) for a in hexagon))
        )
        obstacles.append(Obstacle(f"o{i}", s))
    world = World(
        2,
        (np.zeros(2), np.full(2, 50.0)),
        tuple(obstacles),
        {"g": Target("g", np.array([45.0, 47.0]))},
    )
    model, ctrl = get_model("double_integrator"), get_controller("pfm")
    x0 = np.array([2.0, 3.0, 0.0, 0.0])
    params = model.params.model_validate({})
    robot = RobotSetup("r1", model, params, ctrl, ctrl.params(), x0, "g")
    return Setup(f"{count} {shape}s", world, (robot,), SimConfig(dt=0.01, duration=1e9))


def _against_reference(setup: Setup, steps: int, repeats: int) -> dict[str, Any]:
    from sandbox.sim.reference import reference_scene, run_reference

    ref = reference_scene(
        with_controller(setup, "pfm") if setup.robots[0].controller.kind != "pfm" else setup
    )
    ref_rate = len(setup.robots) * steps / _best(lambda: run_reference(ref, steps), repeats)
    rate = engine_rate(setup, steps, repeats)
    out = {
        "robots": len(setup.robots),
        "obstacles": len(setup.world.obstacles),
        "engine_robot_steps_per_s": round(rate),
        "reference_robot_steps_per_s": round(ref_rate),
        "ratio": round(rate / ref_rate, 2),
    }
    if setup.robots[0].controller.kind == "pfm":
        sim = Simulation(setup, record=False)
        for _ in range(steps):
            sim.step()
        out["max_path_difference_m"] = float(
            np.abs(sim.positions() - run_reference(ref, steps)[0]).max()
        )
    return out


def _replicate(setup: Setup, n: int) -> Setup:
    r = setup.robots[0]
    rng = np.random.default_rng(setup.config.seed)
    lo, hi = setup.world.bounds
    robots = []
    for i in range(n):
        x0 = r.x0.copy()
        x0[: setup.world.dim] = x0[: setup.world.dim] + rng.uniform(-0.5, 0.5, setup.world.dim)
        x0[: setup.world.dim] = np.clip(x0[: setup.world.dim], lo, hi)
        robots.append(replace(r, id=f"r{i}", x0=x0))
    return replace(setup, robots=tuple(robots))


def _stationary_section(setup: Setup, repeats: int) -> dict[str, Any]:
    from sandbox.core.analysis.stationary.search import find_stationary_points
    from sandbox.sim.batch import field_for_robot

    field, _ = field_for_robot(setup, setup.robots[0])
    found = len(find_stationary_points(field).points)  # compiles what needs compiling
    search = _best(lambda: find_stationary_points(field), repeats)
    _, grid = field.grid(200)
    sample = _best(lambda: field.sample(grid), repeats)
    return {
        "scenario": setup.name,
        "obstacles": len(setup.world.obstacles),
        "points": found,
        "search_ms": round(search * 1e3, 1),
        "field_200x200_ms": round(sample * 1e3, 1),
        "ratio_to_field": round(search / sample, 2),
    }


def _basin_section(setup: Setup, grid: int, steps: int) -> dict[str, Any]:
    from sandbox.sim.batch import basin_map

    pfm = with_controller(setup, "pfm")
    duration = steps * setup.config.dt
    start = time.process_time()
    result = basin_map(pfm, controller="pfm", grid=grid, duration=duration)
    cpu = time.process_time() - start
    solo = engine_rate(replace(pfm, robots=pfm.robots[:1]), 300, 2)
    rate = result.robot_steps / cpu
    return {
        "grid": f"{grid}x{grid}",
        "steps": steps,
        "cpu_s": round(cpu, 2),
        "robot_steps_per_s": round(rate),
        "single_robot_steps_per_s": round(solo),
        "ratio_to_single": round(rate / solo, 1),
    }


def _field_section(repeats: int) -> dict[str, Any]:
    from sandbox.report.field_bench import bench_field

    out = bench_field(repeats=repeats)
    return {k: round(v, 1) for k, v in out.items()}


def bench(args: argparse.Namespace) -> int:
    """Run every section and print the figures (``--json``: one object)."""
    quick = bool(getattr(args, "quick", False))
    steps, repeats = (400, 2) if quick else (2000, 3)
    results: dict[str, Any] = {"compiled_kernels": numba_enabled()}
    for shape in ("circle", "polygon"):
        for count in (1, 10, 50):
            scene = bench_scene(count, shape)
            results[f"engine_{count}_{shape}s"] = _against_reference(scene, steps, repeats)
    escape = setup_from_scenario(load_scenario(builtin_dir() / "ch2_escape_2d.json"))
    results["switching"] = {
        "scenario": "ch2_escape_2d",
        **_against_reference(escape, steps, repeats),
    }
    results["switching_stage_b"] = _stage_b_section(escape, steps, repeats)
    setup = setup_from_scenario(load_scenario(builtin_dir() / "round_obstacle.json"))
    single = engine_rate(setup, steps, repeats)
    batch = engine_rate(_replicate(setup, 4096), 10 if quick else 50, 1)
    m = len(setup.world.obstacles)
    results["batch"] = {
        "robots": 4096,
        "robot_steps_per_s": round(batch),
        "robot_obstacle_steps_per_s": round(batch * max(m, 1)),
        "single_robot_steps_per_s": round(single),
        "ratio_to_single": round(batch / single, 1),
    }
    default = setup_from_scenario(load_scenario(default_scenario_path()))
    results["stationary"] = _stationary_section(escape, 2 if quick else 5)
    results["basin"] = _basin_section(default, 32 if quick else 64, 500 if quick else 2000)
    results["field"] = _field_section(5 if quick else 30)
    if getattr(args, "json", False):
        print(json.dumps(results, indent=2))
    else:
        for name, section in results.items():
            if isinstance(section, dict):
                figures = ", ".join(f"{k} = {v}" for k, v in section.items())
            else:
                figures = str(section)
            print(f"{name:>18}: {figures}")
    return 0
