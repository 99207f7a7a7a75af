"""3-D obstacle shapes: :class:`Sphere` and axis-aligned :class:`Box`.

Import these through :mod:`sandbox.core.geometry`.  Conventions (sign, normal,
Hessian, ``cutoff``) are those of :mod:`sandbox.core.shapes2d`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import shapely

from sandbox.core.shapes2d import (
    _TINY,
    BaseShape,
    Distance,
    ball_distance,
    check_positive,
    check_vector,
)
from sandbox.core.types import Array

__all__ = ["Box", "Sphere"]


class _Shape3D(BaseShape):
    _DIM: ClassVar[int] = 3

    def to_shapely(self) -> shapely.Geometry:
        raise NotImplementedError("shapely geometry exists for 2-D shapes only")


@dataclass(frozen=True)
class Sphere(_Shape3D):
    """Ball of ``radius`` about ``center``."""

    center: tuple[float, float, float]
    radius: float
    _c: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", check_vector("center", self.center, 3))
        object.__setattr__(self, "radius", check_positive("radius", self.radius))
        c = np.array(self.center)
        object.__setattr__(self, "_c", c)
        object.__setattr__(self, "_lo", c - self.radius)
        object.__setattr__(self, "_hi", c + self.radius)

    @property
    def reference(self) -> Array:
        return self._c.copy()

    def translated(self, offset: Array) -> Sphere:
        return Sphere(tuple(self._c + check_vector("offset", offset, 3)), self.radius)

    def _exact(self, q: Array, hessian: bool) -> Distance:
        return ball_distance(q, self._c, self.radius, hessian)


@dataclass(frozen=True)
class Box(_Shape3D):
    """Axis-aligned box of ``size = (sx, sy, sz)`` about ``center``.

    Outside, with ``a = |q - c| - size/2`` per axis, ``d = ‖max(a, 0)‖`` and the
    Hessian is ``(diag(a > 0) - n nᵀ) / d``: 0 off a face, ``(I - n nᵀ - e eᵀ)/ρ``
    off an edge of direction ``e``, ``(I - n nᵀ)/ρ`` off a corner.  Inside,
    ``d = max(a)`` (nearest face) and the Hessian is 0.
    """

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    _c: Array = field(init=False, repr=False, compare=False)
    _h: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", check_vector("center", self.center, 3))
        size = check_vector("size", self.size, 3)
        for s in size:
            check_positive("size", s)
        object.__setattr__(self, "size", size)
        c, h = np.array(self.center), np.array(size) / 2.0
        object.__setattr__(self, "_c", c)
        object.__setattr__(self, "_h", h)
        object.__setattr__(self, "_lo", c - h)
        object.__setattr__(self, "_hi", c + h)

    @property
    def reference(self) -> Array:
        return self._c.copy()

    def translated(self, offset: Array) -> Box:
        return Box(tuple(self._c + check_vector("offset", offset, 3)), self.size)

    def _exact(self, q: Array, hessian: bool) -> Distance:
        n = q.shape[0]
        rows = np.arange(n)
        rel = q - self._c
        sign = np.where(rel >= 0.0, 1.0, -1.0)
        a = np.abs(rel) - self._h
        pos = np.maximum(a, 0.0)
        out = np.sqrt(np.einsum("ij,ij->i", pos, pos))
        outside = out > 0.0
        face = a.argmax(axis=1)
        value = np.where(outside, out, a[rows, face])
        normal = np.zeros_like(q)
        normal[rows, face] = sign[rows, face]
        normal[outside] = (pos * sign)[outside] / out[outside, None]
        nearest = np.clip(q, self._lo, self._hi)
        ins = np.flatnonzero(~outside)
        f = face[ins]
        nearest[ins, f] = self._c[f] + sign[ins, f] * self._h[f]
        hess = None
        if hessian:
            curved = outside & (out > _TINY)
            inv = np.divide(1.0, out, out=np.zeros_like(out), where=curved)
            mask = np.eye(3) * (a > 0.0)[:, None, :]
            hess = (mask - normal[:, :, None] * normal[:, None, :]) * inv[:, None, None]
        return Distance(value, normal, nearest, hess)
