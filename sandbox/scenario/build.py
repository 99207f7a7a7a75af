"""From a validated scenario to the core's :class:`~sandbox.core.world.World`.

Shapes map one to one onto :mod:`sandbox.core.geometry` (a polygon keeps its
``rf``), motions onto :mod:`sandbox.core.motion`.  A motion moves the shape's
reference point: the centre, or a polygon's area centroid.  The builders read a
scenario through :class:`~sandbox.scenario.view.ScenarioView` (they are called by
the checks that :class:`~sandbox.scenario.models.Scenario` runs, so they cannot
import it).
"""

from __future__ import annotations

import numpy as np

from sandbox.core import geometry
from sandbox.core import motion as core_motion
from sandbox.core.world import Obstacle as WorldObstacle
from sandbox.core.world import Target as WorldTarget
from sandbox.core.world import World
from sandbox.scenario.parts import (
    BoxObstacle,
    CircleObstacle,
    ConstantVelocityMotion,
    Motion,
    Obstacle,
    PolygonObstacle,
    RectangleObstacle,
    SamplesMotion,
    SineMotion,
    SphereObstacle,
    StaticMotion,
    Target,
    WaypointsMotion,
)
from sandbox.scenario.view import ScenarioView

__all__ = ["build_motion", "build_obstacle", "build_shape", "build_target", "build_world"]


def _pts(points: tuple[tuple[float, ...], ...]) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(c) for c in p) for p in points)


def build_shape(obstacle: Obstacle) -> geometry.Shape:
    """The core shape of ``obstacle`` as placed at t = 0 (``ValueError`` if degenerate)."""
    if isinstance(obstacle, CircleObstacle):
        return geometry.Circle((obstacle.center[0], obstacle.center[1]), obstacle.radius)
    if isinstance(obstacle, RectangleObstacle):
        c, s = obstacle.center, obstacle.size
        return geometry.Rectangle((c[0], c[1]), (s[0], s[1]), obstacle.angle)
    if isinstance(obstacle, PolygonObstacle):
        verts = tuple((float(v[0]), float(v[1])) for v in obstacle.vertices)
        return geometry.Polygon(verts, obstacle.rf)
    if isinstance(obstacle, SphereObstacle):
        c = obstacle.center
        return geometry.Sphere((c[0], c[1], c[2]), obstacle.radius)
    if isinstance(obstacle, BoxObstacle):
        c, s = obstacle.center, obstacle.size
        return geometry.Box((c[0], c[1], c[2]), (s[0], s[1], s[2]))
    raise TypeError(f"unknown obstacle {obstacle!r}")


def build_motion(motion: Motion) -> core_motion.Motion:
    """The core motion of a scenario motion."""
    if isinstance(motion, StaticMotion):
        return core_motion.Static()
    if isinstance(motion, ConstantVelocityMotion):
        return core_motion.ConstantVelocity(tuple(motion.velocity))
    if isinstance(motion, WaypointsMotion):
        return core_motion.Waypoints(_pts(motion.points), motion.speed, motion.loop)
    if isinstance(motion, SineMotion):
        return core_motion.Sine(
            tuple(motion.direction), motion.speed, motion.amplitude, motion.wavenumber
        )
    if isinstance(motion, SamplesMotion):
        return core_motion.Samples(tuple(motion.times), _pts(motion.points))
    raise TypeError(f"unknown motion {motion!r}")


def build_obstacle(obstacle: Obstacle) -> WorldObstacle:
    """The core obstacle (shape at t = 0 plus motion)."""
    return WorldObstacle(obstacle.id, build_shape(obstacle), build_motion(obstacle.motion))


def build_target(target: Target) -> WorldTarget:
    """The core target."""
    position = np.asarray(target.position, dtype=float)
    return WorldTarget(target.id, position, build_motion(target.motion))


def build_world(scenario: ScenarioView) -> World:
    """The :class:`World` of a validated scenario: obstacles, targets and bounds."""
    bounds = (
        np.asarray(scenario.bounds.min, dtype=float),
        np.asarray(scenario.bounds.max, dtype=float),
    )
    return World(
        dim=scenario.dimension,
        bounds=bounds,
        obstacles=tuple(build_obstacle(o) for o in scenario.obstacles),
        targets={t.id: build_target(t) for t in scenario.targets},
    )
