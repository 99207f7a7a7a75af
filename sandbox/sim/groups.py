"""What a run is made of: robots, configuration, setup, and the batches the engine
steps (:class:`Group`: robots that share a model, a controller and their gains)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, replace

import numpy as np
from pydantic import BaseModel

from sandbox.core.controllers import ControllerSpec
from sandbox.core.robots.models import ModelParams, ModelSpec
from sandbox.core.types import Array, BoolArray
from sandbox.core.world import Limits, World

__all__ = ["Group", "RobotSetup", "Setup", "SimConfig", "group_robots", "slice_memory"]


@dataclass(frozen=True)
class RobotSetup:
    """One robot as the engine needs it."""

    id: str
    model: ModelSpec
    model_params: ModelParams
    controller: ControllerSpec
    controller_params: BaseModel
    x0: Array
    target: str


@dataclass(frozen=True)
class SimConfig:
    dt: float = 0.01
    duration: float = 300.0
    goal_tolerance: float = 0.1
    seed: int = 0
    dwell_time: float | None = None


@dataclass(frozen=True)
class Setup:
    """Everything a run needs; built from a scenario by :mod:`sandbox.sim.setup`."""

    name: str
    world: World
    robots: tuple[RobotSetup, ...]
    config: SimConfig = field(default_factory=SimConfig)


@dataclass(frozen=True)
class Group:
    """Robots simulated as one batch (indices into ``Setup.robots``).

    ``controller_params`` is one parameter object, or one per member for a
    controller with ``per_robot_params``.
    """

    members: tuple[int, ...]
    model: ModelSpec
    model_params: ModelParams
    controller: ControllerSpec
    controller_params: BaseModel | tuple[BaseModel, ...]
    targets: tuple[str, ...]

    @property
    def limits(self) -> Limits:
        return self.model_params.limits


def group_robots(robots: tuple[RobotSetup, ...]) -> tuple[Group, ...]:
    """Batch robots whose model and controller (and, unless per-robot, gains) are equal."""
    keys: dict[tuple[object, ...], list[int]] = {}
    for i, r in enumerate(robots):
        gains = None if r.controller.per_robot_params else r.controller_params
        key = (r.model.kind, r.model_params, r.controller.kind, gains)
        keys.setdefault(key, []).append(i)
    groups = []
    for members in keys.values():
        r = robots[members[0]]
        params: BaseModel | tuple[BaseModel, ...] = r.controller_params
        if r.controller.per_robot_params:
            params = tuple(robots[i].controller_params for i in members)
        groups.append(
            Group(
                tuple(members),
                r.model,
                r.model_params,
                r.controller,
                params,
                tuple(robots[i].target for i in members),
            )
        )
    return tuple(groups)


def slice_memory(memory: object, keep: BoolArray, n: int) -> object | None:
    """``memory`` with its per-robot rows ``keep``; ``None`` if it is not sliceable."""
    if not dataclasses.is_dataclass(memory) or isinstance(memory, type):
        return None
    changes = {}
    for f in dataclasses.fields(memory):
        value = getattr(memory, f.name)
        if isinstance(value, np.ndarray) and value.ndim >= 1:
            if value.shape[0] != n:
                return None
            changes[f.name] = value[keep]
        elif isinstance(value, list | tuple | dict):
            return None
    return replace(memory, **changes)  # type: ignore[type-var]
