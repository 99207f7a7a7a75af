"""Build an engine :class:`~sandbox.sim.engine.Setup` from a validated scenario."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sandbox.core.controllers import get_controller
from sandbox.core.robots.models import get_model
from sandbox.scenario import Scenario, build_world
from sandbox.scenario.formation import bound_params
from sandbox.sim.engine import RobotSetup, Setup, SimConfig

__all__ = ["setup_from_scenario", "with_controller"]


def setup_from_scenario(scenario: Scenario, *, duration: float | None = None) -> Setup:
    """The engine's view of ``scenario``; ``duration`` overrides ``sim.duration``."""
    world = build_world(scenario)
    robots = []
    for r in scenario.robots:
        model = get_model(r.model.kind)
        params = r.model_params()
        start = r.start_state()
        x0 = np.asarray(model.initial_state(params, start, scenario.dimension), dtype=np.float64)
        robots.append(
            RobotSetup(
                id=r.id,
                model=model,
                model_params=params,
                controller=get_controller(r.controller.kind),
                controller_params=bound_params(scenario, r, r.controller_params()),
                x0=x0,
                target=r.target,
            )
        )
    sim = scenario.sim
    config = SimConfig(
        dt=sim.dt,
        duration=sim.duration if duration is None else duration,
        goal_tolerance=sim.goal_tolerance,
        dwell_time=sim.dwell_time,
        seed=sim.seed,
    )
    return Setup(scenario.name, world, tuple(robots), config)


def with_controller(setup: Setup, kind: str) -> Setup:
    """Every robot switched to controller ``kind`` with its default gains.

    Raises ``ValueError`` naming the robot when the controller cannot drive it.
    """
    spec = get_controller(kind)
    robots = []
    for r in setup.robots:
        why = spec.incompatibility(r.model.kind, r.model.accepts, setup.world.dim)
        if why is not None:
            raise ValueError(f"robot {r.id}: {why}")
        robots.append(replace(r, controller=spec, controller_params=spec.params()))
    return replace(setup, robots=tuple(robots))
