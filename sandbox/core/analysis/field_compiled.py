"""Compiled clearances for :meth:`~sandbox.core.analysis.field.PotentialField.values`.

The kink-minimum descent evaluates the field some 300 times per search on batches
of a few points, where four kernel calls and their Python wrapping
(:meth:`~sandbox.core.geometry.packed.PackedObstacles.distance`, then
:func:`~sandbox.core.fields.barrier_compiled.field_values`) cost ten times the arithmetic.
:func:`clearances` runs the kernels of :mod:`sandbox.core.geometry.packed_compiled` for every
obstacle kind inside one compiled call, subtracts the robot radius and prepares
``D/max(d, 1e-9·D)`` for numpy's logarithm (the barrier (2.1.5) takes its
logarithms from numpy, whose vectorised ``log`` may differ from libm's in the last
bit).  Only for batches that :meth:`~sandbox.core.geometry.packed.PackedObstacles.exact_for`
says are answered exactly: the same numbers as ``distance`` then, pair by pair.

numba's disk cache does not see changes to kernels in other files, so the kernel
is built as a closure over a hash of :mod:`sandbox.core.geometry.packed_compiled`'s source: the
hash is part of numba's cache key, and an edited ``packed_compiled`` recompiles it.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from sandbox.core.compiled import kernel
from sandbox.core.constants import BARRIER_FLOOR
from sandbox.core.geometry import packed_compiled
from sandbox.core.geometry.packed import PackedObstacles
from sandbox.core.types import Array

__all__ = ["clearances", "kernel_args"]

_FLOOR = BARRIER_FLOOR


def _source_stamp() -> int:
    """60 bits of the SHA-256 of ``packed_compiled.py`` (0 if it cannot be read)."""
    try:
        source = Path(packed_compiled.__file__).read_bytes()
    except OSError:  # pragma: no cover - e.g. a zipped install
        return 0
    return int(hashlib.sha256(source).hexdigest()[:15], 16)


def _build() -> Any:
    stamp = _source_stamp()

    def fill(q, bc, br, bi, rings, xc, xh, xi, radius, D, value, normal, nearest, ratio):  # type: ignore[no-untyped-def]
        if stamp < 0:  # never; ties numba's cache key to packed_compiled's source
            return
        hess = np.zeros((1, 1, 1, 1))
        close = np.zeros((1, 1), dtype=np.bool_)
        packed_compiled.balls(q, bc, br, bi, value, normal, nearest, hess, False)
        for k in range(len(rings)):
            seg, valid, index = rings[k]
            packed_compiled.rings(
                q, seg, valid, index, close, False, value, normal, nearest, hess, False
            )  # fmt: skip
        packed_compiled.boxes(q, xc, xh, xi, close, False, value, normal, nearest, hess, False)
        floor = _FLOOR * D
        n, m = value.shape
        for i in range(n):
            for j in range(m):
                d = value[i, j] - radius
                value[i, j] = d
                # np.maximum(d, floor), NaN kept, then D / it as numpy divides
                ratio[i, j] = D / (d if (d >= floor or d != d) else floor)

    return kernel(fill)


_fill = _build()


def kernel_args(packed: PackedObstacles) -> tuple[Any, ...]:
    """The packed arrays as :func:`clearances` passes them (every kind present,
    empty where the set has none: the kernel's types stay the same)."""
    dim = packed.dim
    b = packed.balls
    balls = (
        (b.center, b.radius, b.index)
        if b is not None
        else (np.zeros((0, dim)), np.zeros(0), np.zeros(0, dtype=np.intp))
    )
    rings = tuple(
        (np.ascontiguousarray(r.seg), np.ascontiguousarray(r.valid), r.index) for r in packed.rings
    ) or ((np.zeros((9, 0, 1)), np.zeros((0, 1), dtype=bool), np.zeros(0, dtype=np.intp)),)
    x = packed.boxes
    boxes = (
        (x.center, x.half, x.index)
        if x is not None
        else (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.intp))
    )
    return (*balls, rings, *boxes)


def clearances(
    q: Array, args: tuple[Any, ...], m: int, radius: float, D: float
) -> tuple[Array, Array, Array]:
    """``(d, ∇d, D/max(d, 1e-9·D))`` ``(N, M)``, ``(N, M, dim)``, ``(N, M)``: robot
    clearances of an exactly answered batch (see the module doc)."""
    n, dim = q.shape
    value, normal, nearest = np.empty((n, m)), np.empty((n, m, dim)), np.empty((n, m, dim))
    ratio = np.empty((n, m))
    _fill(q, *args, radius, D, value, normal, nearest, ratio)
    return value, normal, ratio
