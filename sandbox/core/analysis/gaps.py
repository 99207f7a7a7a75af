"""Gaps between obstacles, for the conditions that need disjoint regions.

:func:`close_pairs` answers "which pairs are closer than ``need``, and how close
is the closest pair" without visiting every pair: axis-aligned bounding boxes
prune the pairs first (a box gap is a lower bound on the shapes' gap), so 10,000
obstacles cost about as many exact gaps as there are neighbours.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.geometry import Box, Circle, Shape, Sphere
from sandbox.core.types import Array

__all__ = ["close_pairs", "shape_gap"]

# Box-candidate pairs examined per vectorised batch (bounds the memory).
_BATCH = 1 << 20


def shape_gap(a: Shape, b: Shape) -> float:
    """Distance between two obstacles (0 when they touch or overlap).

    Exact for circle/sphere pairs, boxes and sphere–box; other 2-D pairs through
    shapely (circles as 256-gons, within ``1e-4·r``).
    """
    if isinstance(a, Circle | Sphere) and isinstance(b, Circle | Sphere):
        ca, cb = np.asarray(a.center, float), np.asarray(b.center, float)
        return max(0.0, float(np.linalg.norm(ca - cb)) - a.radius - b.radius)
    if isinstance(a, Box) and isinstance(b, Box):
        (la, ha), (lb, hb) = a.bounds(), b.bounds()
        gap = np.maximum(0.0, np.maximum(la - hb, lb - ha))
        return float(np.linalg.norm(gap))
    if isinstance(a, Sphere | Box) and isinstance(b, Sphere | Box):
        if isinstance(a, Sphere) and isinstance(b, Box):
            s, box = a, b
        elif isinstance(a, Box) and isinstance(b, Sphere):
            s, box = b, a
        else:  # pragma: no cover - the cases above cover Sphere | Box pairs
            raise TypeError((a, b))
        d = float(box.distance(np.asarray(s.center, float)[None, :]).value[0])
        return max(0.0, d - s.radius)
    return float(a.to_shapely().distance(b.to_shapely()))


def _box_pairs(lo: Array, hi: Array, within: float) -> tuple[Array, Array]:
    """Pairs ``i < j`` whose bounding boxes lie within ``within`` of each other."""
    m = lo.shape[0]
    order = np.argsort(lo[:, 0], kind="stable")
    lo_s, hi_s = lo[order], hi[order]
    # Sweep along x: the boxes after a (in lo_x order) that start before its hi_x + within.
    end = np.searchsorted(lo_s[:, 0], hi_s[:, 0] + within, side="right")
    count = np.maximum(end - np.arange(m) - 1, 0)
    out_i: list[Array] = []
    out_j: list[Array] = []
    a = 0
    while a < m:
        b, total = a, 0
        while b < m and (total + count[b] <= _BATCH or b == a):
            total += int(count[b])
            b += 1
        n = count[a:b]
        first = np.repeat(np.arange(a, b), n)
        second = first + 1 + (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n))
        sep = np.maximum(0.0, np.maximum(lo_s[second] - hi_s[first], lo_s[first] - hi_s[second]))
        ok = np.linalg.norm(sep, axis=1) <= within
        i, j = order[first[ok]], order[second[ok]]
        out_i.append(np.minimum(i, j))
        out_j.append(np.maximum(i, j))
        a = b
    return np.concatenate(out_i), np.concatenate(out_j)


def close_pairs(
    shapes: tuple[Shape, ...], need: float
) -> tuple[list[tuple[int, int, float]], float]:
    """``((i, j, gap) for every pair with gap ≤ need, in (i, j) order; the smallest gap)``.

    The smallest gap is over all pairs (``inf`` with fewer than two obstacles): when
    no pair is within ``need``, the box search widens (doubling) until a pair is.
    """
    if len(shapes) < 2:
        return [], math.inf
    bounds = [s.bounds() for s in shapes]
    lo = np.array([b[0] for b in bounds], dtype=float)
    hi = np.array([b[1] for b in bounds], dtype=float)
    span = float(np.linalg.norm(hi.max(axis=0) - lo.min(axis=0)))
    within = max(need, 1e-9 * max(span, 1.0), 0.0)
    gaps: dict[tuple[int, int], float] = {}
    while True:
        ii, jj = _box_pairs(lo, hi, within)
        for i, j in zip(ii.tolist(), jj.tolist(), strict=True):
            if (i, j) not in gaps:
                gaps[i, j] = shape_gap(shapes[i], shapes[j])
        inside = [g for g in gaps.values() if g <= within]
        if inside or within > span:  # boxes beyond ``within`` are farther than any found
            break
        within *= 2.0
    worst = min(inside) if inside else min(gaps.values(), default=math.inf)
    close = sorted((i, j, g) for (i, j), g in gaps.items() if g <= need)
    return close, worst
