"""The world a robot lives in: obstacles and targets that may move.

:class:`World` is the immutable description; :meth:`World.view` freezes it at a
time ``t`` for one batch of robots into a :class:`WorldView`, which is all a
controller sees.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from sandbox.core.geometry import Distance, Shape, stack_distances
from sandbox.core.motion import Kinematics, Motion, Static
from sandbox.core.types import Array

__all__ = ["Limits", "Obstacle", "Target", "World", "WorldView"]


@dataclass(frozen=True)
class Obstacle:
    """A shape (as placed at ``t = 0``) and the motion of its reference point."""

    id: str
    shape: Shape
    motion: Motion = field(default_factory=Static)

    def at(self, t: float) -> tuple[Shape, Kinematics]:
        kin = self.motion.at(t, self.shape.reference)
        if self.motion.is_static:
            return self.shape, kin
        return self.shape.translated(kin.position - self.shape.reference), kin


@dataclass(frozen=True)
class Target:
    """A goal point, possibly moving (a virtual leader)."""

    id: str
    position: Array
    motion: Motion = field(default_factory=Static)

    def at(self, t: float) -> Kinematics:
        return self.motion.at(t, np.asarray(self.position, dtype=float))


@dataclass(frozen=True)
class Limits:
    """The robot model's bounds a controller may plan with (None: unbounded)."""

    max_speed: float | None = None
    max_accel: float | None = None
    max_turn_rate: float | None = None


@dataclass(frozen=True)
class WorldView:
    """The world at one instant as seen by a batch of ``N`` identical robots.

    Attributes:
        t: time (s).
        goal, goal_velocity, goal_accel: ``(N, dim)`` each robot's target.
        shapes: the obstacles placed at ``t``.
        obstacle_velocity, obstacle_accel: ``(M, dim)``.
        radius: robot radius ``R`` (m); clearances subtract it.
        sensor_range: ``Rs`` (m).
        limits: the model's saturation bounds.
        static: True when no obstacle moves (lets controllers cache geometry).
        dt: the simulation step (s) the command will be held for (0 outside a run).
    """

    t: float
    dim: int
    bounds: tuple[Array, Array]
    goal: Array
    goal_velocity: Array
    goal_accel: Array
    shapes: tuple[Shape, ...]
    obstacle_velocity: Array
    obstacle_accel: Array
    radius: float
    sensor_range: float
    limits: Limits
    static: bool = True
    dt: float = 0.0

    def clearance(
        self, points: Array, *, hessian: bool = False, cutoff: float | None = None
    ) -> Distance:
        """Robot clearances ``d = dist(q, Ωoi) − R`` of ``(N, dim)`` centres, ``(N, M)``.

        ``cutoff`` is in clearance units: clearances above it may be lower bounds.
        """
        if cutoff is not None:
            cutoff = cutoff + self.radius
        dist = stack_distances(self.shapes, points, hessian=hessian, cutoff=cutoff)
        return replace(dist, value=dist.value - self.radius)


@dataclass(frozen=True)
class World:
    """Obstacles, targets and the axis-aligned ``bounds`` of the scene."""

    dim: int
    bounds: tuple[Array, Array]
    obstacles: tuple[Obstacle, ...] = ()
    targets: Mapping[str, Target] = field(default_factory=dict)

    @property
    def static(self) -> bool:
        return all(o.motion.is_static for o in self.obstacles)

    def shapes_at(self, t: float) -> tuple[tuple[Shape, ...], Array, Array]:
        """Placed shapes, velocities ``(M, dim)`` and accelerations ``(M, dim)`` at ``t``."""
        placed = [o.at(t) for o in self.obstacles]
        shapes = tuple(s for s, _ in placed)
        vel = np.array([k.velocity for _, k in placed]).reshape(-1, self.dim)
        acc = np.array([k.acceleration for _, k in placed]).reshape(-1, self.dim)
        return shapes, vel, acc

    def targets_at(self, t: float, target_ids: tuple[str, ...]) -> tuple[Array, Array, Array]:
        """Positions, velocities, accelerations ``(N, dim)`` of the targets ``target_ids``.

        Each distinct target is evaluated once, however many robots share it.
        """
        unique = sorted(set(target_ids))
        index = np.array([unique.index(tid) for tid in target_ids], dtype=int)
        kin = [self.targets[tid].at(t) for tid in unique]
        pos = np.array([k.position for k in kin], dtype=float).reshape(-1, self.dim)
        vel = np.array([k.velocity for k in kin], dtype=float).reshape(-1, self.dim)
        acc = np.array([k.acceleration for k in kin], dtype=float).reshape(-1, self.dim)
        return pos[index], vel[index], acc[index]

    def view(
        self,
        t: float,
        target_ids: tuple[str, ...],
        *,
        radius: float,
        sensor_range: float,
        limits: Limits,
        dt: float = 0.0,
    ) -> WorldView:
        """Freeze the world at ``t`` for robots whose targets are ``target_ids``."""
        shapes, vel, acc = self.shapes_at(t)
        goal, gvel, gacc = self.targets_at(t, target_ids)
        return WorldView(
            t=t,
            dim=self.dim,
            bounds=self.bounds,
            goal=goal,
            goal_velocity=gvel,
            goal_accel=gacc,
            shapes=shapes,
            obstacle_velocity=vel,
            obstacle_accel=acc,
            radius=radius,
            sensor_range=sensor_range,
            limits=limits,
            static=self.static,
            dt=dt,
        )
