"""The world a robot lives in: obstacles and targets that may move.

:class:`World` is the immutable description; :meth:`World.view` freezes it at a
time ``t`` for one batch of robots into a :class:`WorldView`, which is all a
controller sees.  Obstacles reach controllers packed
(:class:`~sandbox.core.geometry.packed.PackedObstacles`): a static world packs once, a
moving one translates the packed arrays.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from sandbox.core.geometry import Distance, Shape
from sandbox.core.geometry.packed import PackedObstacles
from sandbox.core.motion import Kinematics, Motion, Static
from sandbox.core.types import Array

__all__ = ["KnownClearance", "Limits", "Obstacle", "Peers", "Target", "World", "WorldView"]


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
class Peers:
    """The other robots of a run, as a controller that asks for them sees them.

    Attributes:
        ids: robot ids in setup order.
        position, velocity: ``(n_robots, dim)``.
        radius: ``(n_robots,)``.
        index: ``(N,)`` each batch member's own row (a robot is not its own peer).
    """

    ids: tuple[str, ...]
    position: Array
    velocity: Array
    radius: Array
    index: npt.NDArray[np.intp]


@dataclass(frozen=True)
class WorldView:
    """The world at one instant as seen by a batch of ``N`` identical robots.

    Attributes:
        t: time (s).
        goal, goal_velocity, goal_accel: ``(N, dim)`` each robot's target.
        obstacles: the obstacles placed at ``t``, packed (:mod:`sandbox.core.geometry.packed`).
        obstacle_velocity, obstacle_accel: ``(M, dim)``.
        radius: robot radius ``R`` (m); clearances subtract it.
        sensor_range: ``Rs`` (m), a centre distance.
        limits: the model's saturation bounds.
        static: True when no obstacle moves (lets controllers cache geometry).
        dt: the simulation step (s) the command will be held for (0 outside a run).
        peers: the other robots, for controllers that declare ``needs_peers``.
        known: clearances the engine already computed at some points (see
            :meth:`clearance`); an optimisation only, never changes an answer.
    """

    t: float
    dim: int
    bounds: tuple[Array, Array]
    goal: Array
    goal_velocity: Array
    goal_accel: Array
    obstacles: PackedObstacles
    obstacle_velocity: Array
    obstacle_accel: Array
    radius: float
    sensor_range: float
    limits: Limits
    static: bool = True
    dt: float = 0.0
    peers: Peers | None = None
    known: KnownClearance | None = field(default=None, repr=False, compare=False)
    source: World | None = field(default=None, repr=False, compare=False)

    @classmethod
    def of(cls, shapes: Sequence[Shape], **kwargs: Any) -> WorldView:
        """A view of explicit placed ``shapes`` (tests and one-off queries)."""
        dim = int(kwargs["dim"])
        view = cls(obstacles=PackedObstacles.from_shapes(shapes, dim), **kwargs)
        object.__setattr__(view, "_shapes", tuple(shapes))
        return view

    def at(self, t: float, known: KnownClearance | None) -> WorldView:
        """This view at time ``t`` with the clearances ``known``, every other field
        shared; only for a world whose obstacles and targets do not move (the
        engine's per-step view, without rebuilding the frozen dataclass)."""
        view = object.__new__(WorldView)
        view.__dict__.update(self.__dict__)
        view.__dict__["t"] = t
        view.__dict__["known"] = known
        return view

    @property
    def shapes(self) -> tuple[Shape, ...]:
        """The placed obstacle shapes (built on first use; hot paths use ``obstacles``)."""
        cached = self.__dict__.get("_shapes")
        if cached is None:
            if self.source is None:
                raise ValueError("this view was built without shapes")
            cached = self.source.shapes_at(self.t)[0]
            object.__setattr__(self, "_shapes", cached)
        return cached  # type: ignore[no-any-return]

    def clearance(
        self, points: Array, *, hessian: bool = False, cutoff: float | None = None
    ) -> Distance:
        """Robot clearances ``d = dist(q, Ωoi) − R`` of ``(N, dim)`` centres, ``(N, M)``.

        ``cutoff`` is in clearance units: clearances above it may be lower bounds.
        """
        known = self.known
        if known is not None and known.serves(points, hessian, cutoff):
            return known.distance
        if cutoff is not None:
            cutoff = cutoff + self.radius
        dist = self.obstacles.distance(points, hessian=hessian, cutoff=cutoff)
        return replace(dist, value=dist.value - self.radius)


@dataclass(frozen=True)
class KnownClearance:
    """Robot clearances at ``points``, exact up to ``cutoff`` (clearance units)."""

    points: Array
    distance: Distance
    cutoff: float

    def serves(self, points: Array, hessian: bool, cutoff: float | None) -> bool:
        """True if this answers ``clearance(points, hessian=…, cutoff=…)`` exactly."""
        if hessian and self.distance.hessian is None:
            return False
        if (math.inf if cutoff is None else cutoff) > self.cutoff:
            return False
        return points is self.points or (
            points.shape == self.points.shape and bool(np.array_equal(points, self.points))
        )


@dataclass(frozen=True)
class World:
    """Obstacles, targets and the axis-aligned ``bounds`` of the scene."""

    dim: int
    bounds: tuple[Array, Array]
    obstacles: tuple[Obstacle, ...] = ()
    targets: Mapping[str, Target] = field(default_factory=dict)

    @cached_property
    def static(self) -> bool:
        return all(o.motion.is_static for o in self.obstacles)

    @cached_property
    def packed(self) -> PackedObstacles:
        """The obstacles as placed at ``t = 0``, packed."""
        return PackedObstacles.from_shapes([o.shape for o in self.obstacles], self.dim)

    @cached_property
    def _moving(self) -> tuple[int, ...]:
        return tuple(i for i, o in enumerate(self.obstacles) if not o.motion.is_static)

    def placed_at(self, t: float) -> tuple[PackedObstacles, Array, Array]:
        """Packed obstacles, velocities ``(M, dim)`` and accelerations ``(M, dim)`` at ``t``."""
        m = len(self.obstacles)
        vel = np.zeros((m, self.dim))
        acc = np.zeros((m, self.dim))
        if not self._moving:
            return self.packed, vel, acc
        packed = self.packed
        offsets = np.zeros((m, self.dim))
        for i in self._moving:
            ref = packed.reference[i]
            kin = self.obstacles[i].motion.at(t, ref)
            offsets[i] = kin.position - ref
            vel[i] = kin.velocity
            acc[i] = kin.acceleration
        return packed.translated(offsets), vel, acc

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
        placed: tuple[PackedObstacles, Array, Array] | None = None,
        goals: tuple[Array, Array, Array] | None = None,
        peers: Peers | None = None,
        known: KnownClearance | None = None,
    ) -> WorldView:
        """Freeze the world at ``t`` for robots whose targets are ``target_ids``.

        ``placed`` (:meth:`placed_at`) and ``goals`` (:meth:`targets_at`) may be
        given when the caller already has them for ``t``; the engine does.
        """
        packed, vel, acc = self.placed_at(t) if placed is None else placed
        goal, gvel, gacc = self.targets_at(t, target_ids) if goals is None else goals
        return WorldView(
            t=t,
            dim=self.dim,
            bounds=self.bounds,
            goal=goal,
            goal_velocity=gvel,
            goal_accel=gacc,
            obstacles=packed,
            obstacle_velocity=vel,
            obstacle_accel=acc,
            radius=radius,
            sensor_range=sensor_range,
            limits=limits,
            static=self.static,
            dt=dt,
            peers=peers,
            known=known,
            source=self,
        )
