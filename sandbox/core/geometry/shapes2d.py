"""The 2-D obstacle shapes and the boundary-segment tables the distance kernels read.

Import these through :mod:`sandbox.core.geometry`; this module exists only to keep
files small (the :class:`Distance` record and the checks shared with 3-D live in
:mod:`sandbox.core.geometry.kernels`, the base class in :mod:`sandbox.core.geometry.base`;
both re-exported here).  Every ``distance`` is the kernel of
:mod:`sandbox.core.geometry.packed` on arrays precomputed at construction (the ``PACK``
kind of each class says which): no per-point Python or shapely.

The signed distance ``d(q)`` is the clearance of Definition 14's obstacles: positive
outside, negative inside, zero on the boundary.  Its gradient is the outward unit
normal everywhere it is differentiable (inside too), and its Hessian is
``(I - n nᵀ) / ρ`` with ``ρ`` the signed distance to the centre of curvature of the
nearest boundary feature: a vertex (``ρ = d``), a circle's centre (``ρ = ‖q - c‖``)
or zero curvature (flat edge, Hessian 0).  On the medial axis ``d`` is not
differentiable and one of the nearest features is chosen.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import shapely

# Re-exported: shapes3d and geometry import these from here.
from sandbox.core.geometry.base import BaseShape, PackKind
from sandbox.core.geometry.kernels import (
    _TINY,
    Distance,
    as_points,
    check_cutoff,
    check_finite,
    check_positive,
    check_vector,
)
from sandbox.core.types import Array

__all__ = [
    "_TINY",
    "BaseShape",
    "Circle",
    "Distance",
    "Polygon",
    "Rectangle",
    "as_points",
    "check_cutoff",
    "check_finite",
    "check_positive",
    "check_vector",
]
_QUAD_SEGS = 16  # segments per quarter circle for rounded corners (sagitta 1.2e-3 rf)
_CIRCLE_QUAD_SEGS = 64  # for Circle.to_shapely only
_CHUNK = 1 << 16  # points x segments per kernel pass (keeps work arrays in cache)


def _segments(rings: list[Array]) -> Array:
    """``(7, S)`` rows ``ax, ay, dx, dy, 1/|d|², nx, ny`` of closed rings' segments.

    Rings must be oriented with the interior on the left (exterior CCW, holes CW)
    so that ``(dy, -dx)/|d|`` is the outward normal.
    """
    a = np.concatenate([r[:-1] for r in rings])
    d = np.concatenate([r[1:] - r[:-1] for r in rings])
    length2 = np.einsum("ij,ij->i", d, d)
    keep = length2 > 0.0
    a, d, length2 = a[keep], d[keep], length2[keep]
    length = np.sqrt(length2)
    return np.vstack([a.T, d.T, 1.0 / length2, d[:, 1] / length, -d[:, 0] / length])


def _oriented_rings(geom: shapely.Geometry) -> list[Array]:
    """Rings of a (multi)polygon, exterior CCW and holes CW, as closed coordinate arrays."""
    geom = shapely.orient_polygons(geom, exterior_cw=False)
    rings: list[Array] = []
    for part in shapely.get_parts(geom):
        for ring in shapely.get_rings(part):
            rings.append(np.asarray(shapely.get_coordinates(ring), dtype=np.float64))
    return rings


def init_ball(shape: object, dim: int) -> None:
    """Check and cache a disc's or a ball's ``center`` and ``radius`` (frozen dataclass)."""
    center = check_vector("center", shape.center, dim)  # type: ignore[attr-defined]
    radius = check_positive("radius", shape.radius)  # type: ignore[attr-defined]
    c = np.array(center)
    for name, value in (("center", center), ("radius", radius), ("_c", c)):
        object.__setattr__(shape, name, value)
    object.__setattr__(shape, "_lo", c - radius)
    object.__setattr__(shape, "_hi", c + radius)


@dataclass(frozen=True)
class Circle(BaseShape):
    """Disc of ``radius`` about ``center``; ``to_shapely`` is a 256-gon."""

    PACK: ClassVar[PackKind] = "ball"
    center: tuple[float, float]
    radius: float
    _c: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        init_ball(self, 2)

    @property
    def reference(self) -> Array:
        return self._c.copy()

    def translated(self, offset: Array) -> Circle:
        return Circle(tuple(self._c + check_vector("offset", offset, 2)), self.radius)

    def to_shapely(self) -> shapely.Geometry:
        return shapely.Point(self.center).buffer(self.radius, quad_segs=_CIRCLE_QUAD_SEGS)


@dataclass(frozen=True)
class Rectangle(BaseShape):
    """Rectangle of ``size = (width, height)`` about ``center``, turned CCW by ``angle``.

    ``width`` runs along x and ``height`` along y before the rotation.
    """

    PACK: ClassVar[PackKind] = "ring"
    center: tuple[float, float]
    size: tuple[float, float]
    angle: float = 0.0
    _seg: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", check_vector("center", self.center, 2))
        size = check_vector("size", self.size, 2)
        for s in size:
            check_positive("size", s)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "angle", check_finite("angle", self.angle))
        corners = self.corners()
        object.__setattr__(self, "_seg", _segments([np.vstack([corners, corners[:1]])]))
        object.__setattr__(self, "_lo", corners.min(axis=0))
        object.__setattr__(self, "_hi", corners.max(axis=0))

    def corners(self) -> Array:
        """``(4, 2)`` corners in CCW order."""
        w, h = self.size[0] / 2.0, self.size[1] / 2.0
        local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
        c, s = math.cos(self.angle), math.sin(self.angle)
        out: Array = local @ np.array([[c, s], [-s, c]]) + np.array(self.center)
        return out

    @property
    def reference(self) -> Array:
        return np.array(self.center)

    def translated(self, offset: Array) -> Rectangle:
        center = np.array(self.center) + check_vector("offset", offset, 2)
        return Rectangle(tuple(center), self.size, self.angle)

    def to_shapely(self) -> shapely.Geometry:
        return shapely.Polygon(self.corners())


@dataclass(frozen=True)
class Polygon(BaseShape):
    """Simple polygon (convex or concave, either orientation), concave corners rounded.

    With ``rf > 0`` the obstacle is the morphological closing of Definition 14,
    ``P.buffer(rf).buffer(-rf)`` with round joins: every concave corner becomes an arc
    of radius ``rf`` (approximated by chords, 16 per quarter turn, so within
    ``1.2e-3 rf`` of the true arc).  The result is united with ``P`` so convex corners
    stay exact.  ``distance`` and ``to_shapely`` refer to this rounded polygon.
    ``reference`` is the area centroid of the unrounded polygon.
    """

    PACK: ClassVar[PackKind] = "ring"
    vertices: tuple[tuple[float, float], ...]
    rf: float = 0.0
    _seg: Array = field(init=False, repr=False, compare=False)
    _geom: shapely.Geometry = field(init=False, repr=False, compare=False)
    _ref: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        try:
            verts = np.asarray(self.vertices, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"vertices must be (x, y) pairs, got {self.vertices!r}") from exc
        if verts.ndim != 2 or verts.shape[1] != 2 or verts.shape[0] < 3:
            raise ValueError(f"vertices must be >= 3 (x, y) pairs, got shape {verts.shape}")
        if not np.all(np.isfinite(verts)):
            raise ValueError("vertices must be finite")
        rf = check_finite("rf", self.rf, minimum=0.0)
        poly = shapely.Polygon(verts)
        if not poly.is_valid or poly.area <= 0.0:
            raise ValueError(f"invalid polygon: {shapely.is_valid_reason(poly)}")
        geom: shapely.Geometry = poly
        if rf > 0.0:
            opts = {"quad_segs": _QUAD_SEGS, "join_style": "round"}
            closed = poly.buffer(rf, **opts).buffer(-rf, **opts)
            geom = shapely.simplify(shapely.union(closed, poly), 0.0)
        object.__setattr__(self, "vertices", tuple((float(x), float(y)) for x, y in verts))
        object.__setattr__(self, "rf", rf)
        object.__setattr__(self, "_geom", geom)
        object.__setattr__(self, "_seg", _segments(_oriented_rings(geom)))
        object.__setattr__(self, "_ref", np.asarray(poly.centroid.coords[0], dtype=np.float64))
        lo = self._seg[:2].min(axis=1)
        hi = self._seg[:2].max(axis=1)
        object.__setattr__(self, "_lo", lo)
        object.__setattr__(self, "_hi", hi)

    @property
    def reference(self) -> Array:
        return self._ref.copy()

    def translated(self, offset: Array) -> Polygon:
        """The same (rounded) polygon moved by ``offset``; no shapely rework."""
        o = np.array(check_vector("offset", offset, 2))
        moved = copy.copy(self)
        moved.__dict__.pop("_packed", None)
        seg = self._seg.copy()
        seg[:2] += o[:, None]
        verts = tuple((x + o[0], y + o[1]) for x, y in self.vertices)
        for name, val in (
            ("vertices", verts),
            ("_seg", seg),
            ("_geom", shapely.transform(self._geom, lambda c: c + o)),
            ("_ref", self._ref + o),
            ("_lo", self._lo + o),
            ("_hi", self._hi + o),
        ):
            object.__setattr__(moved, name, val)
        return moved

    def to_shapely(self) -> shapely.Geometry:
        return self._geom
