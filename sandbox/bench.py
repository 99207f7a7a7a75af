"""``reactive-sandbox bench``: throughput figures, reported as numbers and ratios.

Never asserted in tests (wall-clock times depend on the machine).  Sections:

- ``engine``: the single-robot engine on ``round_obstacle.json``, robot-steps/s;
- ``batch``: the same scenario with 4096 robots in one batch, and the ratio;
- ``stationary``: stationary points of the default scenario's field (10 obstacles);
- ``basin``: a 64 × 64 basin map of 2,000 steps on the default scenario under pfm,
  its robot-steps/s and the ratio to the single-robot engine on the same scenario;
- ``field``: the browser's field + level curves, 200 × 200 grid, 10 polygons.

``--quick`` shrinks the repetitions and the basin grid (32 × 32, 500 steps).
The browser session's frame rate and drag latency need Chromium:
``python -m sandbox.ui.bench``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import replace
from typing import Any

import numpy as np

from sandbox.scenario import load_scenario
from sandbox.scenario.catalog import default_scenario_path, scenario_dir
from sandbox.sim.engine import Setup, Simulation
from sandbox.sim.setup import setup_from_scenario, with_controller

__all__ = ["bench", "engine_rate"]


def engine_rate(setup: Setup, steps: int) -> float:
    """Robot-steps per second of ``steps`` engine steps (no recording)."""
    sim = Simulation(setup, record=False)
    start = time.perf_counter()
    for _ in range(steps):
        sim.step()
    elapsed = time.perf_counter() - start
    return len(setup.robots) * steps / elapsed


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
    from sandbox.core.analysis.stationary import find_stationary_points
    from sandbox.sim.batch import field_for_robot

    field, _ = field_for_robot(setup, setup.robots[0])
    times, found = [], 0
    for _ in range(repeats):
        start = time.perf_counter()
        found = len(find_stationary_points(field).points)
        times.append((time.perf_counter() - start) * 1e3)
    return {
        "scenario": setup.name,
        "obstacles": len(setup.world.obstacles),
        "points": found,
        "median_ms": round(statistics.median(times), 1),
    }


def _basin_section(setup: Setup, grid: int, steps: int) -> dict[str, Any]:
    from sandbox.sim.batch import basin_map

    pfm = with_controller(setup, "pfm")
    duration = steps * setup.config.dt
    start = time.perf_counter()
    result = basin_map(pfm, controller="pfm", grid=grid, duration=duration)
    wall = time.perf_counter() - start
    solo = engine_rate(replace(pfm, robots=pfm.robots[:1]), 300)
    rate = result.robot_steps / wall
    return {
        "grid": f"{grid}x{grid}",
        "steps": steps,
        "wall_s": round(wall, 2),
        "robot_steps_per_s": round(rate),
        "single_robot_steps_per_s": round(solo),
        "ratio_to_single": round(rate / solo, 1),
    }


def _field_section(repeats: int) -> dict[str, Any]:
    from sandbox.ui.bench import bench_field

    out = bench_field(repeats=repeats)
    return {k: round(v, 1) for k, v in out.items()}


def bench(args: argparse.Namespace) -> int:
    """Run every section and print the figures (``--json``: one object)."""
    quick = bool(getattr(args, "quick", False))
    results: dict[str, Any] = {}
    setup = setup_from_scenario(load_scenario(scenario_dir() / "round_obstacle.json"))
    single = engine_rate(setup, 500 if quick else 3000)
    results["engine"] = {"scenario": "round_obstacle", "robot_steps_per_s": round(single)}
    batch = engine_rate(_replicate(setup, 4096), 20 if quick else 100)
    results["batch"] = {
        "robots": 4096,
        "robot_steps_per_s": round(batch),
        "ratio_to_single": round(batch / single, 1),
    }
    default = setup_from_scenario(load_scenario(default_scenario_path()))
    results["stationary"] = _stationary_section(default, 3 if quick else 10)
    results["basin"] = _basin_section(default, 32 if quick else 64, 500 if quick else 2000)
    results["field"] = _field_section(5 if quick else 30)
    if getattr(args, "json", False):
        print(json.dumps(results, indent=2))
    else:
        for name, section in results.items():
            figures = ", ".join(f"{k} = {v}" for k, v in section.items())
            print(f"{name:>12}: {figures}")
    return 0
