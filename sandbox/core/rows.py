"""Row-wise vector helpers for ``(N, dim)`` batches, written for tiny ``N``.

``np.linalg.norm`` and ``np.einsum`` pay several microseconds of Python dispatch
per call, which dominates when a batch holds one robot; these use ufuncs only.
"""

from __future__ import annotations

import numpy as np

from sandbox.core.constants import DIVISION_FLOOR
from sandbox.core.types import Array

__all__ = ["clip_norm", "row_dot", "row_norm"]


def row_dot(a: Array, b: Array) -> Array:
    """``(N,)`` dot products of the rows of ``a`` and ``b``."""
    return np.add.reduce(a * b, axis=1)  # type: ignore[no-any-return]


def row_norm(x: Array) -> Array:
    """``(N,)`` Euclidean norms of the rows of ``x``."""
    return np.sqrt(np.add.reduce(x * x, axis=1))  # type: ignore[no-any-return]


def clip_norm(x: Array, bound: float | None) -> Array:
    """Rows of ``x`` scaled down to norm ``bound`` (``None``: unchanged)."""
    if bound is None:
        return x
    scale = np.minimum(1.0, bound / np.maximum(row_norm(x), DIVISION_FLOOR))
    return x * scale[:, None]  # type: ignore[no-any-return]
