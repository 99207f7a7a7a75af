"""Edits a user makes to a running world, as pure functions on core objects.

Dragging moves the *drawn* position of a thing at the current time ``t``; for an
object with a prescribed motion this shifts its whole trajectory (its ``t = 0``
placement) by the same offset.  :func:`rebuild` swaps a new :class:`Setup` into a
running simulation while keeping every robot's state, the clock and the statistics.

A scenario loaded from a file is edited through its document
(:mod:`sandbox.session.direct`); these edit the setup itself only for a drag's
preview, and for a setup built in code (no document: the setup is all there is).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from pydantic import BaseModel

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.controllers.registry import DesignInputs, memory_gains
from sandbox.core.world import Obstacle, Target, World
from sandbox.sim.engine import Setup, Simulation

__all__ = [
    "controller_choices",
    "design_gains",
    "move_obstacle",
    "move_robot_start",
    "move_target",
    "obstacle_position",
    "peers",
    "rebuild",
    "reset_gains",
    "restart_reason",
    "robot_start",
    "same_robots",
    "scenario_params",
    "set_params",
    "switch_controller",
    "unfit",
]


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


def same_robots(a: Setup, b: Setup) -> bool:
    """The same robots, models and starts: a run can go on from ``a`` in ``b``."""
    if len(a.robots) != len(b.robots):
        return False
    return all(
        r.id == q.id
        and r.model.kind == q.model.kind
        and r.model_params == q.model_params
        and np.array_equal(r.x0, q.x0)
        for r, q in zip(a.robots, b.robots, strict=True)
    )


def peers(setup: Setup, index: int) -> list[int]:
    """Robots sharing robot ``index``'s controller kind (gain edits apply to all)."""
    kind = setup.robots[index].controller.kind
    return [i for i, r in enumerate(setup.robots) if r.controller.kind == kind]


def scenario_params(original: Setup | None, index: int, kind: str) -> BaseModel:
    """Robot ``index``'s gains for ``kind``: the scenario's when it used ``kind``, else defaults."""
    if original is not None and index < len(original.robots):
        robot = original.robots[index]
        if robot.controller.kind == kind:
            return robot.controller_params
    return CONTROLLERS[kind].params()


def unfit(setup: Setup, kind: str) -> str | None:
    """Why controller ``kind`` cannot drive every robot of ``setup`` (its models, the
    world's dimension), or ``None`` if it can: the controllers' own rule
    (:meth:`~sandbox.core.controllers.registry.ControllerSpec.incompatibility`), the one
    validation applies.  Raises ``KeyError`` for an unknown kind."""
    spec = CONTROLLERS.get(kind)
    if spec is None:
        raise KeyError(f"unknown controller {kind!r}")
    for r in setup.robots:
        why = spec.incompatibility(r.model.kind, r.model.accepts, setup.world.dim)
        if why is not None:
            return f"robot {r.id}: {why}"
    return None


def controller_choices(setup: Setup | None) -> dict[str, str | None]:
    """Every registered controller kind, with why it cannot drive ``setup``'s robots
    (``None``: it can; every kind can without a setup)."""
    return {kind: None if setup is None else unfit(setup, kind) for kind in CONTROLLERS}


def switch_controller(setup: Setup, original: Setup | None, kind: str) -> Setup | str:
    """Every robot driven by controller ``kind``, or the reason it cannot be.

    Raises ``KeyError`` for an unknown kind.
    """
    why = unfit(setup, kind)
    if why is not None:
        return why
    spec = CONTROLLERS[kind]
    robots = tuple(
        replace(r, controller=spec, controller_params=scenario_params(original, i, kind))
        for i, r in enumerate(setup.robots)
    )
    return replace(setup, robots=robots)


def set_params(setup: Setup, index: int, params: BaseModel) -> Setup:
    """Robot ``index``'s controller (and its peers') with the gains ``params``
    (validated by the caller: :func:`sandbox.session.inputs.checked_gain`)."""
    robots = list(setup.robots)
    for i in peers(setup, index):
        robots[i] = replace(robots[i], controller_params=params)
    return replace(setup, robots=tuple(robots))


def reset_gains(setup: Setup, original: Setup | None, index: int) -> Setup:
    """Robot ``index``'s peers back to the scenario's (or default) gains."""
    kind = setup.robots[index].controller.kind
    robots = list(setup.robots)
    for i in peers(setup, index):
        robots[i] = replace(robots[i], controller_params=scenario_params(original, i, kind))
    return replace(setup, robots=tuple(robots))


def restart_reason(old: Setup, new: Setup) -> str | None:
    """Why a run in ``old`` cannot go on in ``new``, or ``None`` if it can.

    A run goes on only under the laws it ran: not after a robot's controller changed,
    nor after a gain its law's memory holds changed (the params model's
    ``memory_gains``, :func:`~sandbox.core.controllers.registry.memory_gains`: a stored
    level of ``P`` (2.3.5), a region entered (3.2.7) …).  Any other gain takes effect
    at the next step.
    """
    if old.robots is new.robots:
        return None
    for r, q in zip(old.robots, new.robots, strict=False):
        if r.controller.kind != q.controller.kind:
            return f"the controller changed from {r.controller.kind} to {q.controller.kind}"
    for r, q in zip(old.robots, new.robots, strict=False):
        if r.controller_params is q.controller_params or r.controller_params == q.controller_params:
            continue
        a, b = r.controller_params.model_dump(), q.controller_params.model_dump()
        held = memory_gains(type(q.controller_params))
        changed = sorted(k for k in held if a.get(k) != b.get(k))
        if changed:
            return f"{', '.join(changed)} changed, which {q.controller.kind}'s memory holds"
    return None


def rebuild(old: Simulation, setup: Setup, *, keep_memory: bool) -> Simulation:
    """``old`` continued with ``setup``: same states, clock and stats (:meth:`Simulation.edit`)."""
    old.edit(setup, keep_memory=keep_memory)
    return old


def design_gains(setup: Setup, index: int) -> tuple[BaseModel, str]:
    """Robot ``index``'s gains by its controller's gain design, and a report.

    The report names the gains set and every condition of the controller as
    ✓/✗ under the new gains.  ``ValueError`` when the controller has no design,
    the model gives it nothing to design from, or the designed gains leave
    their bounds.
    """
    from sandbox.core.analysis.conditions.base import check_conditions
    from sandbox.report.analysis import condition_inputs

    robot = setup.robots[index]
    design = robot.controller.theorem_gains
    if design is None:
        raise ValueError(f"{robot.controller.title} has no gain design in the thesis")
    inputs = condition_inputs(setup, index)
    ctx = DesignInputs(robot.model_params.limits, inputs.target_speed, inputs.obstacle_speed)
    params = design.apply(robot.controller_params, ctx)
    if params is None:
        raise ValueError(f"{design.source} needs the model's speed and turn-rate bounds")
    old = robot.controller_params.model_dump()
    changed = [f"{k} = {v:.4g}" for k, v in params.model_dump().items() if v != old[k]]
    results = check_conditions(condition_inputs(set_params(setup, index, params), index))
    marks = ", ".join(f"{'✓' if r.holds else '✗'} {r.source}" for r in results)
    gains = ", ".join(changed) or "the gains already follow it"
    return params, f"{design.source}: {gains}. Conditions: {marks or 'none apply'}."
