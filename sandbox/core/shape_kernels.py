"""Shared numpy routines of the obstacle shapes: the :class:`Distance` record,
argument checks, the ``cutoff`` machinery, the ball distance and :class:`BaseShape`.

Used by :mod:`sandbox.core.shapes2d` and :mod:`sandbox.core.shapes3d` (which
re-export what they use); import shapes through :mod:`sandbox.core.geometry`.
Conventions (sign, normal, Hessian) are described in :mod:`sandbox.core.shapes2d`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from sandbox.core.types import Array, BoolArray

__all__ = [
    "BaseShape",
    "Distance",
    "Exact",
    "as_points",
    "ball_distance",
    "check_cutoff",
    "check_finite",
    "check_positive",
    "check_vector",
    "curvature_hessian",
    "cutoff_distances",
    "with_cutoff",
]

_TINY = 1e-12  # |ρ| below this: Hessian reported as 0 (never divide by ~0)


@dataclass(frozen=True)
class Distance:
    """Signed distance of ``N`` points to one shape.

    Attributes:
        value: ``(N,)`` signed clearance, ``> 0`` outside, ``< 0`` inside.
        normal: ``(N, dim)`` gradient of ``value``: the outward unit normal at the
            nearest boundary point.
        nearest: ``(N, dim)`` nearest boundary point.
        hessian: ``(N, dim, dim)`` Hessian of ``value`` when requested, else ``None``.
    """

    value: Array
    normal: Array
    nearest: Array
    hessian: Array | None = None


Exact = Callable[[Array, bool], Distance]


def as_points(points: Array, dim: int) -> Array:
    """``points`` as a float64 ``(N, dim)`` array, or ``ValueError``."""
    q = np.asarray(points, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != dim:
        raise ValueError(f"points must have shape (N, {dim}), got {q.shape}")
    return q


def check_vector(name: str, value: object, dim: int) -> tuple[float, ...]:
    """A finite ``dim``-vector as a tuple of floats, or ``ValueError``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be {dim} numbers, got {value!r}") from exc
    if arr.shape != (dim,):
        raise ValueError(f"{name} must have length {dim}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return tuple(float(x) for x in arr)


def check_finite(name: str, value: object, *, minimum: float = -math.inf) -> float:
    """A finite float ``>= minimum``, or ``ValueError``."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if not (math.isfinite(x) and x >= minimum):
        raise ValueError(f"{name} must be finite and >= {minimum}, got {value!r}")
    return x


def check_positive(name: str, value: object) -> float:
    """A finite float ``> 0``, or ``ValueError``."""
    x = check_finite(name, value)
    if not x > 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return x


def curvature_hessian(normal: Array, rho: Array, curved: BoolArray) -> Array:
    """``(I - n nᵀ) / ρ`` where ``curved`` and ``|ρ| > _TINY``, else 0."""
    dim = normal.shape[1]
    ok = curved & (np.abs(rho) > _TINY)
    inv = np.divide(1.0, rho, out=np.zeros_like(rho), where=ok)
    proj = np.eye(dim) - normal[:, :, None] * normal[:, None, :]
    return proj * inv[:, None, None]


def check_cutoff(cutoff: float) -> float:
    """``cutoff`` as a float ``>= 0`` (``inf`` allowed), or ``ValueError``."""
    c = float(cutoff)
    if not c >= 0.0:
        raise ValueError(f"cutoff must be >= 0, got {cutoff!r}")
    return c


def cutoff_distances(
    q: Array, lo: Array, hi: Array, cutoff: float, hessian: bool, exact: Sequence[Exact]
) -> Distance:
    """``(N, M, ...)`` distances to ``M`` shapes with boxes ``lo, hi`` (``(M, dim)``).

    Shape ``j``'s ``exact`` runs only on points within ``cutoff`` of its box; the
    others get the box distance (a lower bound ``> cutoff``), the box's normal and
    nearest point, and a zero Hessian.  The box quantities are computed straight in
    the output layout (``(N, M * dim)`` rows) with few temporaries: large fresh
    allocations are what costs most here.
    """
    cutoff = check_cutoff(cutoff)
    n, dim = q.shape
    m = len(exact)
    normal = np.tile(q, (1, m))
    nearest = np.clip(normal, lo.ravel(), hi.ravel())
    normal -= nearest
    normal3 = normal.reshape(n, m, dim)
    value = normal3[..., 0] * normal3[..., 0]
    tmp = np.empty_like(value)
    for i in range(1, dim):
        value += np.multiply(normal3[..., i], normal3[..., i], out=tmp)
    np.sqrt(value, out=value)
    # Where the box distance is 0 the gap is 0 too: any finite divisor gives 0.
    np.divide(1.0, np.maximum(value, _TINY, out=tmp), out=tmp)
    for i in range(dim):
        normal3[..., i] *= tmp
    nearest3 = nearest.reshape(n, m, dim)
    hess = np.zeros((n, m, dim, dim)) if hessian else None
    close = np.ascontiguousarray((value <= cutoff).T)
    for j, fn in enumerate(exact):
        idx = np.flatnonzero(close[j])
        if idx.size == 0:
            continue
        sub = fn(q[idx], hessian)
        value[idx, j] = sub.value
        normal3[idx, j] = sub.normal
        nearest3[idx, j] = sub.nearest
        if hess is not None and sub.hessian is not None:
            hess[idx, j] = sub.hessian
    return Distance(value, normal3, nearest3, hess)


def with_cutoff(
    q: Array, lo: Array, hi: Array, cutoff: float | None, hessian: bool, exact: Exact
) -> Distance:
    """One shape's distance, exact where within ``cutoff`` of its box ``[lo, hi]``.

    ``cutoff=None`` means exact everywhere; see :func:`cutoff_distances`.
    """
    if cutoff is None:
        return exact(q, hessian)
    d = cutoff_distances(q, lo[None], hi[None], cutoff, hessian, [exact])
    n, dim = q.shape
    hess = None if d.hessian is None else d.hessian.reshape(n, dim, dim)
    return Distance(d.value.reshape(n), d.normal.reshape(n, dim), d.nearest.reshape(n, dim), hess)


def ball_distance(q: Array, center: Array, radius: float, hessian: bool) -> Distance:
    """Signed distance to a circle or sphere: ``‖q - c‖ - r``, Hessian ``(I-nnᵀ)/‖q-c‖``.

    At the centre the normal is ``e₁`` and the Hessian 0.
    """
    rel = q - center
    r = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    ok = r > _TINY
    normal = np.zeros_like(q)
    normal[:, 0] = 1.0
    np.divide(rel, r[:, None], out=normal, where=ok[:, None])
    hess = curvature_hessian(normal, r, ok) if hessian else None
    return Distance(r - radius, normal, center + radius * normal, hess)


class BaseShape:
    """Shared behaviour; subclasses set ``_DIM``, ``_lo``, ``_hi`` and ``_exact``."""

    _DIM: ClassVar[int] = 2
    _lo: Array
    _hi: Array

    @property
    def dim(self) -> int:
        return self._DIM

    def bounds(self) -> tuple[Array, Array]:
        """Axis-aligned bounding box ``(min, max)`` of the shape."""
        return self._lo.copy(), self._hi.copy()

    def _exact(self, q: Array, hessian: bool) -> Distance:
        raise NotImplementedError

    def distance(
        self, points: Array, *, hessian: bool = False, cutoff: float | None = None
    ) -> Distance:
        """Signed distance of ``(N, dim)`` points (``cutoff``: see :func:`with_cutoff`)."""
        q = as_points(points, self._DIM)
        return with_cutoff(q, self._lo, self._hi, cutoff, hessian, self._exact)
