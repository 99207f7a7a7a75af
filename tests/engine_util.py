"""Build engine setups directly from core objects (no scenario file)."""

from __future__ import annotations

import numpy as np

from sandbox.core.controllers import get_controller
from sandbox.core.geometry import Shape
from sandbox.core.robots.models import DoubleIntegratorParams, get_model
from sandbox.core.world import Obstacle, Target, World
from sandbox.sim.engine import RobotSetup, Setup, SimConfig


def point_mass_setup(
    starts: list[tuple[float, float]],
    goal: tuple[float, float],
    shapes: list[Shape],
    *,
    controller: str = "pfm",
    duration: float = 60.0,
    bounds: tuple[tuple[float, float], tuple[float, float]] = ((0, 0), (20, 20)),
    **gains: float,
) -> Setup:
    spec = get_controller(controller)
    model = get_model("double_integrator")
    world = World(
        dim=2,
        bounds=(np.array(bounds[0], float), np.array(bounds[1], float)),
        obstacles=tuple(Obstacle(f"o{i}", s) for i, s in enumerate(shapes)),
        targets={"goal": Target("goal", np.array(goal, float))},
    )
    robots = tuple(
        RobotSetup(
            id=f"r{i}",
            model=model,
            model_params=DoubleIntegratorParams(),
            controller=spec,
            controller_params=spec.params(**gains),
            x0=np.array([*s, 0.0, 0.0]),
            target="goal",
        )
        for i, s in enumerate(starts)
    )
    return Setup("test", world, robots, SimConfig(dt=0.01, duration=duration))
