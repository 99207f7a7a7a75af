"""``reactive-sandbox bench``: throughput figures, reported as numbers and ratios.

Never asserted in tests (wall-clock times depend on the machine).  Sections:

- ``engine``: single-robot engine on ``round_obstacle.json``, robot-steps per second;
- ``batch``: the same scenario with 4096 robots in one batch, and the ratio;
- sections contributed by other layers when they are installed
  (:mod:`sandbox.ui.bench`, :mod:`sandbox.sim.batch`).
"""

from __future__ import annotations

import argparse
import importlib
import json
import time
from dataclasses import replace
from typing import Any

import numpy as np

from sandbox.scenario import load_scenario
from sandbox.scenario.catalog import scenario_dir
from sandbox.sim.engine import Setup, Simulation
from sandbox.sim.setup import setup_from_scenario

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


def bench(args: argparse.Namespace) -> int:
    quick = bool(getattr(args, "quick", False))
    results: dict[str, Any] = {}
    setup = setup_from_scenario(load_scenario(scenario_dir() / "round_obstacle.json"))
    steps = 500 if quick else 3000
    single = engine_rate(setup, steps)
    results["engine"] = {"scenario": "round_obstacle", "robot_steps_per_s": round(single)}
    batch = engine_rate(_replicate(setup, 4096), 20 if quick else 100)
    results["batch"] = {
        "robots": 4096,
        "robot_steps_per_s": round(batch),
        "ratio_to_single": round(batch / single, 1),
    }
    for module in ("sandbox.sim.batch", "sandbox.ui.bench"):
        try:
            mod = importlib.import_module(module)
        except ImportError:
            continue
        fn = getattr(mod, "bench_sections", None)
        if callable(fn):
            results.update(fn(quick=quick))
    if getattr(args, "json", False):
        print(json.dumps(results, indent=2))
    else:
        for name, section in results.items():
            figures = ", ".join(f"{k} = {v}" for k, v in section.items())
            print(f"{name:>12}: {figures}")
    return 0
