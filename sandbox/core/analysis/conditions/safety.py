"""The safety degree ``τ`` of Definition 3 (Ch. 2), for Lemma 2.3.2's ``D ≤ 0.5τ``.

``τ`` is the largest clearance (obstacle distance minus the robot radius) that a
collision-free path from the robot's start to its goal can keep throughout,
computed as a widest path on a grid (cell ≤ ``D/4``; accurate to about one cell).
Re-exported by :mod:`sandbox.core.analysis.conditions.base`.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.analysis.field import PAIR_BLOCK, PotentialField
from sandbox.core.types import Array

__all__ = ["safety_degree"]

INF = math.inf


def safety_degree(field: PotentialField, start: Array, *, resolution: int | None = None) -> float:
    """``τ`` of Definition 3 from ``start`` to the goal, as a widest path on a grid.

    The value of a path is the smallest robot clearance along it; ``τ`` is the
    largest value over paths (0 when the goal cannot be reached).  Grid: cells of
    at most ``D/4`` (at most 256 per axis in 2-D, 64 in 3-D), face and diagonal
    neighbours in 2-D, face neighbours in 3-D.
    """
    dim = field.dim
    lo, hi = field.bounds
    cap = 256 if dim == 2 else 64
    if resolution is None:
        cells = np.ceil((hi - lo) / (field.D / 4.0)).astype(int) + 1
        res = [int(np.clip(c, 16, cap)) for c in cells]
    else:
        res = [int(resolution)] * dim
    axes, pts = field.grid(res)
    shape = tuple(len(a) for a in axes)
    clear = np.full(pts.shape[0], INF)
    if field.shapes:  # exact at every distance (no cutoff), a bounded block of rows at a time
        rows = max(1, PAIR_BLOCK // len(field.shapes))
        for a in range(0, pts.shape[0], rows):
            d = field.packed.distance(pts[a : a + rows]).value
            clear[a : a + rows] = d.min(axis=1) - field.radius
    c = np.minimum(clear, float(np.linalg.norm(hi - lo))).reshape(shape)

    def cell(p: Array) -> tuple[int, ...]:
        return tuple(
            int(
                np.clip(np.rint((p[k] - lo[k]) / (hi[k] - lo[k]) * (shape[k] - 1)), 0, shape[k] - 1)
            )
            for k in range(dim)
        )

    s_cell, g_cell = cell(np.asarray(start, float)), cell(np.asarray(field.goal, float))
    # The endpoints' own clearances are exact, not cell samples.
    c_start = float(field.clearance(np.asarray(start, float)[None, :])[0])
    c_goal = float(field.clearance(np.asarray(field.goal, float)[None, :])[0])
    w = np.full(shape, -INF)
    w[s_cell] = min(c[s_cell], c_start)
    offsets: list[tuple[int, ...]]
    if dim == 2:
        offsets = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)]
    else:
        offsets = [tuple(int(k == a) * s for k in range(dim)) for a in range(dim) for s in (-1, 1)]
    for _ in range(int(np.prod(shape))):
        best = np.full(shape, -INF)
        for off in offsets:
            src = tuple(slice(max(0, -o), n - max(0, o)) for o, n in zip(off, shape, strict=True))
            dst = tuple(slice(max(0, o), n - max(0, -o)) for o, n in zip(off, shape, strict=True))
            np.maximum(best[dst], w[src], out=best[dst])
        new = np.maximum(w, np.minimum(best, c))
        if np.array_equal(new, w):
            break
        w = new
    tau = float(w[g_cell])
    if not math.isfinite(tau):
        return 0.0
    return max(0.0, min(tau, c_start, c_goal))
