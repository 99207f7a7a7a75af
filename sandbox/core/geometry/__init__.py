"""Obstacle shapes and their vectorised signed distance (the thesis's clearance).

Every shape answers :meth:`Shape.distance` for an ``(N, dim)`` array of points
with a :class:`Distance`: the signed clearance ``d`` (``> 0`` outside, ``< 0``
inside), its gradient (outward unit normal), the nearest boundary point and, on
request, the Hessian of ``d`` used by Newton's method on the potentials.  The
repulsive potentials of the thesis depend on the obstacle only through ``d``, so
this module is the whole obstacle model.

Concave polygon corners may be rounded with radius ``rf``: the morphological closing
of Definition 14, see :class:`Polygon`.

``cutoff`` is a hot-path hint: points farther than ``cutoff`` from a shape's
bounding box may be answered with the box distance (a lower bound ``> cutoff``),
box normal / nearest point and a zero Hessian.  Repulsion vanishes beyond a
distance ``D``, so callers pass ``cutoff = D`` and pay only for nearby points.

The shapes live in :mod:`sandbox.core.geometry.shapes2d` and :mod:`sandbox.core.geometry.shapes3d`;
import them from here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
import shapely

from sandbox.core.geometry.packed import PackedObstacles
from sandbox.core.geometry.shapes2d import Circle, Distance, Polygon, Rectangle
from sandbox.core.geometry.shapes3d import Box, Sphere
from sandbox.core.types import Array

__all__ = [
    "Box",
    "Circle",
    "Distance",
    "Polygon",
    "Rectangle",
    "Shape",
    "Sphere",
    "stack_distances",
]


class Shape(Protocol):
    """What every obstacle shape offers."""

    @property
    def dim(self) -> int:
        """Ambient dimension, 2 or 3."""
        ...

    def distance(
        self, points: Array, *, hessian: bool = False, cutoff: float | None = None
    ) -> Distance:
        """Signed distance of ``(N, dim)`` points."""
        ...

    def translated(self, offset: Array) -> Shape:
        """The same shape moved by ``offset`` (``(dim,)``)."""
        ...

    @property
    def reference(self) -> Array:
        """``(dim,)`` point a motion moves: centre, or a polygon's area centroid."""
        ...

    def bounds(self) -> tuple[Array, Array]:
        """Axis-aligned bounding box ``(min, max)``."""
        ...

    def to_shapely(self) -> shapely.Geometry:
        """The shape as shapely geometry (2-D only; 3-D raises NotImplementedError)."""
        ...


def stack_distances(
    shapes: Sequence[Shape],
    points: Array,
    *,
    hessian: bool = False,
    cutoff: float | None = None,
) -> Distance:
    """Distances of ``N`` points to ``M`` shapes, shape axis second.

    Returns ``value (N, M)``, ``normal (N, M, dim)``, ``nearest (N, M, dim)`` and
    ``hessian (N, M, dim, dim)`` (or ``None``).  ``M == 0`` gives empty axes.  The
    shapes are packed for the call (:class:`~sandbox.core.geometry.packed.PackedObstacles`);
    callers that ask repeatedly keep a packed set instead.
    """
    q = np.asarray(points, dtype=np.float64)
    if q.ndim != 2:
        raise ValueError(f"points must have shape (N, dim), got {q.shape}")
    return PackedObstacles.from_shapes(shapes, q.shape[1]).distance(
        q, hessian=hessian, cutoff=cutoff
    )
