"""Newton seeds of the stationary-point search (:mod:`sandbox.core.analysis.stationary.search`).

Around every obstacle a regular grid over its bounding box grown by ``D + R``,
kept in the repelling band and slid along the normal to where the normal forces of
``Pa`` (2.1.3) and ``Pr`` (2.1.5) balance; raw grid seeds where repelling regions
overlap; only seeds where the forces face each other (as they do near a
stationary point, Definition 4).  See the search's module doc, step 1.
"""

from __future__ import annotations

import numpy as np

from sandbox.core.analysis.field import LOCAL_FROM, PAIR_BLOCK, PotentialField
from sandbox.core.analysis.stationary.cells import first_rows
from sandbox.core.analysis.stationary.kinks import search_length
from sandbox.core.geometry import Shape
from sandbox.core.types import Array, BoolArray

__all__ = ["seed_points", "seed_spacing"]


def seed_spacing(field: PotentialField, shape: Shape) -> float:
    """Seed spacing around one obstacle: ``min(D, 2·size, ℓ)/4``.

    ``size`` is the largest side of the obstacle's bounding box and ``ℓ`` the
    search length (:func:`~sandbox.core.analysis.stationary.kinks.search_length`).
    ``D/4`` alone fails for a large ``D``: the stationary points' Newton basins
    scale with the obstacles and their gaps, not with the repelling range, and a
    ``D = 1000`` field on a 20 m scene would get a single seed.
    """
    lo, hi = shape.bounds()
    size = float(np.max(np.asarray(hi, float) - np.asarray(lo, float)))
    ell = search_length(field)
    return min(field.D, 2.0 * size, ell) / 4.0 if size > 0.0 else ell / 4.0


def seed_points(
    field: PotentialField, *, spacing: float | None = None, seeds_per_axis: int | None = None
) -> Array:
    """Newton seeds ``(N, dim)`` around every obstacle (see the module doc)."""
    dim = field.dim
    cap = seeds_per_axis if seeds_per_axis is not None else (48 if dim == 2 else 20)
    lo_b, hi_b = field.bounds
    spacings = [
        seed_spacing(field, shape) if spacing is None else spacing for shape in field.shapes
    ]
    h = min(spacings, default=spacing or search_length(field) / 4.0)
    grow = field.D + field.radius
    goal = np.asarray(field.goal, dtype=float)
    k1, k2, D, R = field.k1, field.k2, field.D, field.radius
    parts = [goal[None, :]]
    multi: list[Array] = []
    for shape, hs in zip(field.shapes, spacings, strict=True):
        lo, hi = shape.bounds()
        lo = np.maximum(lo - grow, lo_b)
        hi = np.minimum(hi + grow, hi_b)
        if np.any(hi <= lo):
            continue
        axes = []
        for k in range(dim):
            n = int(np.clip(np.ceil((hi[k] - lo[k]) / hs) + 1, 2, cap))
            # Half a cell inset: seeds never sit exactly on a symmetry line.
            step = (hi[k] - lo[k]) / n
            axes.append(lo[k] + step * (np.arange(n) + 0.5))
        mesh = np.meshgrid(*axes, indexing="ij")
        grid = np.stack([m.ravel() for m in mesh], axis=1)
        dist = shape.distance(grid, cutoff=grow)
        d = dist.value - R
        band = (d > 0.0) & (d < D)
        foot, normal = dist.nearest[band], dist.normal[band]
        # Slide along the normal to where the normal components balance,
        # 2k1(a + R + d) = k2(1/d − 1/D) with a = ⟨foot − qg, n⟩: a quadratic in d.
        a = np.einsum("ij,ij->i", foot - goal, normal)
        bq = k2 / D + 2.0 * k1 * (a + R)
        ds = (-bq + np.sqrt(bq * bq + 8.0 * k1 * k2)) / (4.0 * k1)
        ok = ds < D
        parts.append(foot[ok] + (R + ds[ok])[:, None] * normal[ok])
        multi.append(grid[band])
    pts = np.concatenate(parts)
    if not field.shapes:
        return pts[:0]
    pts = pts[first_rows(np.round(pts / (h / 3.0)).astype(np.int64))]
    # Where repelling regions overlap the single-obstacle balance is only a guess:
    # keep the raw grid seeds there too.
    raw = np.concatenate(multi) if multi else np.zeros((0, dim))
    raw = raw[_near_two_boxes(field, raw, grow)]
    if raw.shape[0]:
        active = np.zeros(raw.shape[0], dtype=np.int64)
        for rows, sub, _ in field.parts(raw):
            active[rows] = (sub.distances(raw[rows]).value < D).sum(axis=1)
        pts = np.concatenate([pts, raw[active >= 2]])
    keep = np.zeros(pts.shape[0], dtype=bool)
    for b, sub, _ in field.parts(pts):
        s = sub.sample(pts[b])
        d = s.min_clearance
        # At q* the forces balance, ∇Pa = −∇Pr; where they point 90° or more apart
        # from that (⟨∇Pa, −∇Pr⟩ ≤ 0) no stationary point is near.
        facing = np.einsum("ij,ij->i", s.attractive.gradient, -s.repulsive.gradient) > 0.0
        keep[b] = (d > 0.0) & (d < D) & facing
    keep[0] = True  # the goal
    return pts[keep]


def _near_two_boxes(field: PotentialField, q: Array, reach: float) -> BoolArray:
    """Which points lie within ``reach`` (widened by ``1e-9`` of itself) of two or more
    obstacles' bounding boxes.

    The others cannot be inside two repelling regions (the box distance is a lower
    bound of the distance), so the exact count of :func:`seed_points` skips them.
    From :data:`~sandbox.core.analysis.field.LOCAL_FROM` obstacles on, every point.
    """
    packed = field.packed
    if q.shape[0] == 0 or packed.m < 2:
        return np.zeros(q.shape[0], dtype=bool)
    if packed.m >= LOCAL_FROM:  # many obstacles: the tiles of parts() bound the work
        return np.ones(q.shape[0], dtype=bool)
    out = np.empty(q.shape[0], dtype=bool)
    limit = (reach * (1.0 + 1e-9)) ** 2
    rows = max(1, PAIR_BLOCK // packed.m)
    for s in range(0, q.shape[0], rows):
        qt = q[s : s + rows].T  # (dim, n): long inner loops
        gap2 = np.zeros((packed.m, qt.shape[1]))
        for k in range(q.shape[1]):
            gap = np.maximum(packed.lo[:, k, None] - qt[k], qt[k] - packed.hi[:, k, None])
            np.maximum(gap, 0.0, out=gap)
            gap2 += gap * gap
        out[s : s + rows] = np.count_nonzero(gap2 <= limit, axis=0) >= 2
    return out
