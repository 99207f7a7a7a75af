"""Edits a user makes to a running world, as pure functions on core objects.

Dragging moves the *drawn* position of a thing at the current time ``t``; for an
object with a prescribed motion this shifts its whole trajectory (its ``t = 0``
placement) by the same offset.  :func:`rebuild` swaps a new :class:`Setup` into a
running simulation while keeping every robot's state, the clock and the statistics.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sandbox.core.world import Obstacle, Target, World
from sandbox.sim.engine import Setup, Simulation

__all__ = [
    "move_obstacle",
    "move_robot_start",
    "move_target",
    "obstacle_position",
    "rebuild",
    "robot_start",
    "set_robot_controller",
]

_STATS = (
    "collided",
    "collision_time",
    "time_to_goal",
    "min_clearance",
    "path_length",
    "max_speed",
    "max_accel",
    "trapped_events",
)


def obstacle_position(world: World, index: int, t: float) -> np.ndarray:
    """Reference point (centre or centroid) of obstacle ``index`` at time ``t``."""
    obstacle = world.obstacles[index]
    return np.asarray(obstacle.motion.at(t, obstacle.shape.reference).position, dtype=float)


def move_obstacle(world: World, index: int, position: np.ndarray, t: float) -> World:
    """The world with obstacle ``index`` drawn at ``position`` at time ``t``."""
    delta = np.asarray(position, dtype=float) - obstacle_position(world, index, t)
    if not np.any(delta):
        return world
    old = world.obstacles[index]
    moved = Obstacle(old.id, old.shape.translated(delta), old.motion)
    obstacles = (*world.obstacles[:index], moved, *world.obstacles[index + 1 :])
    return replace(world, obstacles=obstacles)


def move_target(world: World, target_id: str, position: np.ndarray, t: float) -> World:
    """The world with target ``target_id`` at ``position`` at time ``t``."""
    old = world.targets[target_id]
    delta = np.asarray(position, dtype=float) - old.at(t).position
    if not np.any(delta):
        return world
    targets = dict(world.targets)
    targets[target_id] = Target(old.id, np.asarray(old.position, float) + delta, old.motion)
    return replace(world, targets=targets)


def robot_start(setup: Setup, index: int) -> np.ndarray:
    """Start position of robot ``index`` (the first ``dim`` entries of its state)."""
    return np.asarray(setup.robots[index].x0[: setup.world.dim], dtype=float)


def move_robot_start(setup: Setup, index: int, position: np.ndarray) -> Setup:
    """The setup with robot ``index`` starting at ``position`` (heading, speed kept)."""
    robot = setup.robots[index]
    x0 = np.array(robot.x0, dtype=float)
    x0[: setup.world.dim] = np.asarray(position, dtype=float)
    robots = list(setup.robots)
    robots[index] = replace(robot, x0=x0)
    return replace(setup, robots=tuple(robots))


def set_robot_controller(setup: Setup, indices: list[int], spec: object, params: object) -> Setup:
    """The setup with robots ``indices`` driven by controller ``spec`` with ``params``."""
    robots = list(setup.robots)
    for i in indices:
        robots[i] = replace(robots[i], controller=spec, controller_params=params)
    return replace(setup, robots=tuple(robots))


def _rows(sim: Simulation) -> dict[int, np.ndarray]:
    return {r: sim.x[gi][k] for gi, g in enumerate(sim.groups) for k, r in enumerate(g.members)}


def rebuild(old: Simulation, setup: Setup, *, keep_memory: bool) -> Simulation:
    """A simulation of ``setup`` that continues ``old``: same states, clock and stats.

    ``setup`` must have the same robots and models as ``old.setup`` (controllers,
    gains and the world may differ).  Controller memories are kept only when
    ``keep_memory`` and the batching is unchanged; otherwise each controller is
    initialised afresh at the current state and time.
    """
    new = Simulation(setup, record=False)
    rows = _rows(old)
    for gi, g in enumerate(new.groups):
        new.x[gi] = np.stack([rows[r] for r in g.members]).astype(float)
    new.t, new.steps = old.t, old.steps
    for name in _STATS:
        setattr(new, name, np.array(getattr(old, name), copy=True))
    new.collision_obstacle = list(old.collision_obstacle)
    same = [
        (a.members, a.controller.kind) == (b.members, b.controller.kind)
        for a, b in zip(old.groups, new.groups, strict=False)
    ]
    if keep_memory and len(old.groups) == len(new.groups) and all(same):
        new.memory = list(old.memory)
        new.telemetry = list(old.telemetry)
        return new
    for gi, g in enumerate(new.groups):
        state = g.model.observe(g.model_params, new.x[gi])
        p = g.model_params
        view = setup.world.view(
            new.t,
            g.targets,
            radius=float(getattr(p, "radius", 0.0)),
            sensor_range=float(getattr(p, "sensor_range", np.inf)),
            limits=g.limits,
        )
        new.memory[gi] = g.controller.init(state, view, g.controller_params)
    return new
