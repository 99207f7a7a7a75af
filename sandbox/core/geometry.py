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

The shapes live in :mod:`sandbox.core.shapes2d` and :mod:`sandbox.core.shapes3d`;
import them from here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np
import shapely

from sandbox.core.shapes2d import Circle, Distance, Polygon, Rectangle, cutoff_distances
from sandbox.core.shapes3d import Box, Sphere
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
    ``hessian (N, M, dim, dim)`` (or ``None``).  ``M == 0`` gives empty axes.
    """
    q = np.asarray(points, dtype=np.float64)
    if q.ndim != 2:
        raise ValueError(f"points must have shape (N, dim), got {q.shape}")
    n, dim = q.shape
    for shape in shapes:
        if shape.dim != dim:
            raise ValueError(f"shape {shape!r} has dim {shape.dim}, points have dim {dim}")
    if not shapes:
        return Distance(
            np.zeros((n, 0)),
            np.zeros((n, 0, dim)),
            np.zeros((n, 0, dim)),
            np.zeros((n, 0, dim, dim)) if hessian else None,
        )
    if cutoff is not None:
        boxes = [shape.bounds() for shape in shapes]
        lo = np.array([b[0] for b in boxes], dtype=np.float64)
        hi = np.array([b[1] for b in boxes], dtype=np.float64)
        exact = [_exact_of(shape) for shape in shapes]
        return cutoff_distances(q, lo, hi, cutoff, hessian, exact)
    value = np.empty((n, len(shapes)))
    normal = np.empty((n, len(shapes), dim))
    nearest = np.empty((n, len(shapes), dim))
    hess = np.empty((n, len(shapes), dim, dim)) if hessian else None
    for j, shape in enumerate(shapes):
        d = shape.distance(q, hessian=hessian)
        value[:, j], normal[:, j], nearest[:, j] = d.value, d.normal, d.nearest
        if hess is not None:
            hess[:, j] = d.hessian
    return Distance(value, normal, nearest, hess)


def _exact_of(shape: Shape) -> Callable[[Array, bool], Distance]:
    def exact(points: Array, hessian: bool) -> Distance:
        return shape.distance(points, hessian=hessian)

    return exact
