"""Shared pieces of the obstacle shapes: the :class:`Distance` record and argument checks.

The bottom of the geometry package: it imports nothing of it.  Used by the packed
kernels (:mod:`sandbox.core.geometry.packed`), the shapes' base class
(:mod:`sandbox.core.geometry.base`) and the shapes of
:mod:`sandbox.core.geometry.shapes2d` and :mod:`sandbox.core.geometry.shapes3d` (which
re-export what they use); import shapes through :mod:`sandbox.core.geometry`.
Conventions (sign, normal, Hessian) are described in :mod:`sandbox.core.geometry.shapes2d`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sandbox.core.constants import TINY
from sandbox.core.types import Array

__all__ = [
    "Distance",
    "as_points",
    "check_cutoff",
    "check_finite",
    "check_positive",
    "check_vector",
]

_TINY = TINY  # |ρ| below this: Hessian reported as 0 (never divide by ~0)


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


def check_cutoff(cutoff: float) -> float:
    """``cutoff`` as a float ``>= 0`` (``inf`` allowed), or ``ValueError``."""
    c = float(cutoff)
    if not c >= 0.0:
        raise ValueError(f"cutoff must be >= 0, got {cutoff!r}")
    return c
