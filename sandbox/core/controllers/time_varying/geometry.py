"""Obstacle preparation for the Ch. 3 time-varying controller.

- **Ω′o** (Definition 14): every polygon's concave corners are rounded with arcs of
  radius ``rf`` (:class:`~sandbox.core.geometry.Polygon` with ``rf``, a morphological
  closing; a polygon that already carries a larger ``rf`` keeps it).  Circles and
  rectangles are convex and stay as they are.
- **Ω′′o** is Ω′o grown by ``Ds``.  It is never built: for a point outside,
  ``d(q, Ω′′o) = d(q, Ω′o) − Ds`` exactly, so the controller measures distances to
  Ω′o and subtracts ``Ds``.

The rounding runs shapely once per world (:meth:`Prepared.build`, at ``init``); a
moving world then only translates the prepared obstacles (their reference points
follow the world's), and a static one reuses them every step.  Distances go
through :class:`~sandbox.core.geometry.packed.PackedObstacles` (packed once here; a
world without obstacles through :func:`~sandbox.core.geometry.stack_distances`).

:func:`obstacle_outlines` gives the rings of Ω′o, Ω′′o, the repelling region and
Ω*o for drawing (shapely, not for the hot path).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from sandbox.core.geometry import Distance, Polygon, Shape, stack_distances
from sandbox.core.geometry.packed import PackedObstacles
from sandbox.core.types import Array

__all__ = ["GoalGeometry", "Prepared", "obstacle_outlines", "round_shape"]


def round_shape(shape: Shape, rf: float) -> Shape:
    """``shape`` as Ω′oi of Definition 14: a polygon's concave corners rounded with ``rf``."""
    if isinstance(shape, Polygon) and rf > shape.rf:
        return Polygon(shape.vertices, rf=rf)
    return shape


@dataclass(frozen=True)
class Prepared:
    """Ω′o for one world, as placed when it was prepared.

    Attributes:
        shapes: the rounded obstacles (Definition 14).
        refs: ``(M, 2)`` reference points of the world's shapes they were built
            from (a moving world translates them by the change of these).
        rf: the rounding radius used.
        packed: ``shapes`` packed for the distance kernels (``None`` without obstacles).
    """

    shapes: tuple[Shape, ...]
    refs: Array
    rf: float
    packed: PackedObstacles | None = None

    @classmethod
    def build(cls, world_shapes: tuple[Shape, ...], rf: float) -> Prepared:
        shapes = tuple(round_shape(s, rf) for s in world_shapes)
        refs = np.array([s.reference for s in world_shapes], dtype=float).reshape(-1, 2)
        return cls(
            shapes, refs, float(rf), PackedObstacles.from_shapes(shapes, 2) if shapes else None
        )

    @property
    def m(self) -> int:
        return len(self.shapes)

    def follow(self, world_shapes: tuple[Shape, ...]) -> Prepared:
        """The same obstacles moved with the world's (translations only)."""
        refs = np.array([s.reference for s in world_shapes], dtype=float).reshape(-1, 2)
        off = refs - self.refs
        if not np.any(off):
            return self
        shapes = tuple(s.translated(o) for s, o in zip(self.shapes, off, strict=True))
        packed = None if self.packed is None else self.packed.translated(off)
        return Prepared(shapes, refs, self.rf, packed)

    def distance(self, points: Array, cutoff: float | None = None) -> Distance:
        """Signed distances ``(N, M)`` of ``points`` to Ω′o (radius 0), with normals and
        nearest points; beyond ``cutoff`` they may be lower bounds."""
        if self.packed is not None:
            return self.packed.distance(points, cutoff=cutoff)
        return stack_distances(self.shapes, points, cutoff=cutoff)


def prepare(
    world_static: bool, world_shapes: tuple[Shape, ...], rf: float, cached: Prepared | None
) -> Prepared:
    """Ω′o for the current world: ``cached`` when still valid, translated, or rebuilt."""
    if cached is not None and cached.rf == rf and cached.m == len(world_shapes):
        return cached if world_static else cached.follow(world_shapes)
    return Prepared.build(world_shapes, rf)


@dataclass(frozen=True)
class GoalGeometry:
    """The goal's nearest points on each Ω′oi (for ``qgc`` of Definition 18).

    ``goal`` ``(N, 2)``; ``value`` ``(N, M)`` distances; ``nearest``, ``normal``
    ``(N, M, 2)``.  Exact (no cutoff): the goal may be far from the obstacle.
    """

    goal: Array
    value: Array
    nearest: Array
    normal: Array

    @classmethod
    def of(cls, prepared: Prepared, goal: Array) -> GoalGeometry:
        g = np.array(goal, dtype=float, copy=True)
        if prepared.m == 0:
            n = g.shape[0]
            return cls(g, np.zeros((n, 0)), np.zeros((n, 0, 2)), np.zeros((n, 0, 2)))
        d = prepared.distance(g)
        return cls(g, d.value, d.nearest, d.normal)

    def valid_for(self, goal: Array) -> bool:
        return self.goal.shape == goal.shape and bool(np.array_equal(self.goal, goal))


def obstacle_outlines(
    shapes: tuple[Shape, ...], rf: float, offsets: dict[str, float]
) -> dict[str, list[Array]]:
    """Closed rings ``(K, 2)`` of the rounded obstacles Ω′o grown by each offset.

    ``offsets`` maps a name to a distance (m), e.g. ``{"rounded": 0, "grown": Ds,
    "repelling": Ds + Di, "largest": Ds + D*}`` for Ω′o, Ω′′o, Ω̄′′o and Ω*o.
    Overlapping regions merge.  For drawing only (shapely).
    """
    out: dict[str, list[Array]] = {}
    if not shapes:
        return {name: [] for name in offsets}
    union = shapely.union_all([round_shape(s, rf).to_shapely() for s in shapes])
    for name, off in offsets.items():
        geom = union.buffer(off, quad_segs=16) if off > 0 else union
        rings: list[Array] = []
        for part in shapely.get_parts(geom):
            for ring in shapely.get_rings(part):
                rings.append(np.asarray(shapely.get_coordinates(ring), dtype=float))
        out[name] = rings
    return out
