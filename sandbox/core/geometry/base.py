"""The obstacle shapes' base class: :class:`BaseShape`, whose ``distance`` is the packed kernels'.

Above :mod:`sandbox.core.geometry.packed` (which packs any shape by its
:attr:`BaseShape.PACK` kind, importing no shape module) and below the shapes of
:mod:`sandbox.core.geometry.shapes2d` and :mod:`sandbox.core.geometry.shapes3d`; import
shapes through :mod:`sandbox.core.geometry`.
"""

from __future__ import annotations

from typing import ClassVar, Literal

from sandbox.core.geometry.kernels import Distance, as_points
from sandbox.core.geometry.packed import PackedObstacles
from sandbox.core.types import Array

__all__ = ["BaseShape", "PackKind"]

#: How :class:`~sandbox.core.geometry.packed.PackedObstacles` stores a shape: a ball
#: (centre ``_c``, ``radius``), a ring of boundary segments (``_seg``) or an
#: axis-aligned box (centre ``_c``, half sizes ``_h``); ``""``: not packable.
PackKind = Literal["ball", "ring", "box", ""]


class BaseShape:
    """Shared behaviour; subclasses set ``_DIM``, ``PACK``, ``_lo`` and ``_hi``.

    :meth:`distance` packs the shape on first use and asks the kernels of
    :mod:`sandbox.core.geometry.packed`, which every caller of many shapes uses too: one
    implementation of each distance.
    """

    _DIM: ClassVar[int] = 2
    #: The packed kernel that answers for this shape (see :data:`PackKind`).
    PACK: ClassVar[PackKind] = ""
    _lo: Array
    _hi: Array

    @property
    def dim(self) -> int:
        return self._DIM

    def bounds(self) -> tuple[Array, Array]:
        """Axis-aligned bounding box ``(min, max)`` of the shape."""
        return self._lo.copy(), self._hi.copy()

    def distance(
        self, points: Array, *, hessian: bool = False, cutoff: float | None = None
    ) -> Distance:
        """Signed distance of ``(N, dim)`` points.

        ``cutoff``: points farther than it from the shape's bounding box may be
        answered with the box distance (a lower bound), its normal and nearest
        point and a zero Hessian.
        """
        q = as_points(points, self._DIM)
        packed = self.__dict__.get("_packed")
        if packed is None:
            packed = PackedObstacles.from_shapes([self], self._DIM)
            object.__setattr__(self, "_packed", packed)
        d = packed.distance(q, hessian=hessian, cutoff=cutoff)
        hess = None if d.hessian is None else d.hessian[:, 0]
        return Distance(d.value[:, 0], d.normal[:, 0], d.nearest[:, 0], hess)
