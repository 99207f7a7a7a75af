"""The attractive potential's level curves drawn as the circles they are.

``Pa = k1‖q − qg‖²`` (2.1.3): on a horizontal slice at height ``z`` its level set
``Pa = L`` is the circle about the goal of radius ``r = √(L/k1 − (z − zg)²)``,
clipped to the grid's rectangle.  Tracing it with contourpy costs a pass over the
whole grid per level; here it costs a few vectorised operations on the circles'
crossings with the grid lines.

- Exact curves (:func:`circle_segments`): a vertex where the circle crosses a grid
  line inside the rectangle, as contourpy puts one on every cell edge the curve
  crosses (contourpy's vertex interpolates ``Pa`` linearly along the edge, so it
  lies within ``cell²/(8r)`` of the circle).
- Simplified curves (:func:`circle_sets` with ``tolerance > 0``): vertices at an
  even angular step whose chords stay within ``tolerance`` of the circle (sagitta
  ``r(1 − cos(Δθ/2))``), plus the circle's crossings with the rectangle.

Between two angularly consecutive vertices an arc is wholly inside the rectangle
or wholly outside it (the rectangle's sides are among the vertices' lines), so
each chord is kept when its arc's midpoint is inside.
"""

from __future__ import annotations

import numpy as np

from sandbox.core.types import Array

__all__ = ["SAG_MARGIN", "circle_radii", "circle_segments", "circle_sets"]

#: The simplified chords' sagitta stays within this share of the tolerance, so
#: the chords are within the tolerance of contourpy's (interpolated) lines too.
SAG_MARGIN = 0.8


def circle_radii(levels: Array, k1: float, dz2: float) -> Array:
    """The radius of each level's circle (``NaN`` where the level is not reached)."""
    r2 = np.asarray(levels, dtype=float) / k1 - dz2
    return np.sqrt(np.where(r2 > 0.0, r2, np.nan))


#: Vertices of the circles: level index, angle about the centre, and x, y.
_Vertices = tuple[np.ndarray, Array, Array, Array]


def _grid_crossings(centre: Array, radii: Array, xs: Array, ys: Array) -> _Vertices:
    """Every crossing of a circle with a grid line inside the rectangle
    ``[xs[0], xs[-1]] × [ys[0], ys[-1]]`` (radius 0 for no circle)."""
    cx, cy = float(centre[0]), float(centre[1])
    r = radii[:, None]
    ks, angles, px, py = [], [], [], []
    for lines, c, other, lo, hi, vertical in (
        (xs, cx, cy, ys[0], ys[-1], True),
        (ys, cy, cx, xs[0], xs[-1], False),
    ):
        d = (lines - c)[None, :]
        with np.errstate(invalid="ignore"):
            half = np.sqrt(r * r - d * d)  # NaN where the line misses the circle
        for sign in (1.0, -1.0):
            along = other + sign * half
            k, i = np.nonzero((along >= lo) & (along <= hi) & (half > 0.0))
            dd, hh = d[0, i], sign * half[k, i]
            ks.append(k)
            at, on = lines[i], along[k, i]
            if vertical:
                angles.append(np.arctan2(hh, dd))
                px.append(at)
                py.append(on)
            else:
                angles.append(np.arctan2(dd, hh))
                px.append(on)
                py.append(at)
    return tuple(np.concatenate(v) for v in (ks, angles, px, py))  # type: ignore[return-value]


def _chords(
    centre: Array, radii: Array, vertices: _Vertices, xs: Array, ys: Array
) -> tuple[Array, np.ndarray]:
    """Chords between angularly consecutive vertices of each circle whose arc lies
    in the rectangle: ``(segments (S, 2, 2), level index (S,))`` by level."""
    k, angle, px, py = vertices
    if k.size == 0:
        return np.zeros((0, 2, 2)), np.zeros(0, dtype=np.int32)
    order = np.argsort(k * 8.0 + angle)  # by circle, then angle (in [-π, π])
    k, angle = k[order], angle[order]
    start = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    # Each vertex's successor on its circle: the next one, the last wraps to the first.
    nxt = np.arange(1, k.size + 1)
    nxt[np.r_[start[1:] - 1, k.size - 1]] = start
    a1 = angle[nxt]
    a1 = np.where(a1 <= angle, a1 + 2.0 * np.pi, a1)
    span = a1 - angle  # no chord for a repeated vertex (a circle through a node)
    r = radii[k]
    mid = 0.5 * (angle + a1)
    mx, my = centre[0] + r * np.cos(mid), centre[1] + r * np.sin(mid)
    inside = (mx >= xs[0]) & (mx <= xs[-1]) & (my >= ys[0]) & (my <= ys[-1])
    i0 = np.flatnonzero(inside & (span > 1e-12) & (span < 2.0 * np.pi - 1e-12))
    i1 = order[nxt[i0]]
    j0 = order[i0]
    segs = np.column_stack([px[j0], py[j0], px[i1], py[i1]]).reshape(-1, 2, 2)
    return segs, k[i0].astype(np.int32)


def circle_segments(centre: Array, radii: Array, xs: Array, ys: Array) -> tuple[Array, np.ndarray]:
    """The circles' exact curves as segments ``(S, 2, 2)`` and each one's level index."""
    ok = np.isfinite(radii)
    vertices = _grid_crossings(centre, np.where(ok, radii, 0.0), xs, ys)
    return _chords(centre, radii, vertices, xs, ys)


def circle_sets(centre: Array, radii: Array, xs: Array, ys: Array, tolerance: float) -> list[Array]:
    """Segments per level: exact (``tolerance <= 0``) or simplified to ``tolerance``."""
    if tolerance <= 0:
        segs, k = circle_segments(centre, radii, xs, ys)
    else:
        ok = np.isfinite(radii)
        r = np.where(ok, radii, 0.0)
        box = _grid_crossings(centre, r, xs[[0, -1]], ys[[0, -1]])
        sag = SAG_MARGIN * tolerance
        with np.errstate(invalid="ignore", divide="ignore"):
            step = 2.0 * np.arccos(np.clip(1.0 - sag / r, -1.0, 1.0))
        n = np.where(ok & (r > 0), np.maximum(8, np.ceil(2.0 * np.pi / step)), 0).astype(np.intp)
        uk = np.repeat(np.arange(r.size), n)
        ua = (np.arange(uk.size) - np.repeat(np.cumsum(n) - n, n)) * (2.0 * np.pi) / n[uk] - np.pi
        ux, uy = centre[0] + r[uk] * np.cos(ua), centre[1] + r[uk] * np.sin(ua)
        vertices = tuple(np.concatenate(v) for v in zip((uk, ua, ux, uy), box, strict=True))
        segs, k = _chords(centre, radii, vertices, xs, ys)  # type: ignore[arg-type]
    bounds = np.searchsorted(k, np.arange(1, radii.size))
    return np.split(segs, bounds)
