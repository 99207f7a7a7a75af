"""3-D obstacle shapes: :class:`Sphere` and axis-aligned :class:`Box`.

Import these through :mod:`sandbox.core.geometry`.  Conventions (sign, normal,
Hessian, ``cutoff``) are those of :mod:`sandbox.core.geometry.shapes2d`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import shapely

from sandbox.core.geometry.base import BaseShape, PackKind
from sandbox.core.geometry.kernels import check_positive, check_vector
from sandbox.core.geometry.shapes2d import init_ball
from sandbox.core.types import Array

__all__ = ["Box", "Sphere"]


class _Shape3D(BaseShape):
    _DIM: ClassVar[int] = 3

    def to_shapely(self) -> shapely.Geometry:
        raise NotImplementedError("shapely geometry exists for 2-D shapes only")


@dataclass(frozen=True)
class Sphere(_Shape3D):
    """Ball of ``radius`` about ``center``."""

    PACK: ClassVar[PackKind] = "ball"
    center: tuple[float, float, float]
    radius: float
    _c: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        init_ball(self, 3)

    @property
    def reference(self) -> Array:
        return self._c.copy()

    def translated(self, offset: Array) -> Sphere:
        return Sphere(tuple(self._c + check_vector("offset", offset, 3)), self.radius)


@dataclass(frozen=True)
class Box(_Shape3D):
    """Axis-aligned box of ``size = (sx, sy, sz)`` about ``center``.

    Outside, with ``a = |q - c| - size/2`` per axis, ``d = ‖max(a, 0)‖`` and the
    Hessian is ``(diag(a > 0) - n nᵀ) / d``: 0 off a face, ``(I - n nᵀ - e eᵀ)/ρ``
    off an edge of direction ``e``, ``(I - n nᵀ)/ρ`` off a corner.  Inside,
    ``d = max(a)`` (nearest face) and the Hessian is 0.
    """

    PACK: ClassVar[PackKind] = "box"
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
