"""The compiled path of :mod:`sandbox.core.geometry.packed`: the same kernels as loops, by numba.

Optional (``pip install "reactive-sandbox[fast]"``); whether these or the numpy
kernels run is decided by :func:`sandbox.core.compiled.numba_enabled` alone.  Every
loop below performs the floating-point operations of the numpy kernels in the same
order, so both paths give the same numbers to the last bit; the numpy path stays
the reference in the tests and the fallback when numba is missing or
``REACTIVE_SANDBOX_NUMBA=0``.  Functions compile on first use and are cached on disk.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.compiled import kernel
from sandbox.core.constants import TINY

__all__ = ["balls", "box_fill", "boxes", "rings"]

_TINY = TINY  # a global: numba freezes it into the compiled code


@kernel
def balls(q, center, radius, index, value, normal, nearest, hess, want_hess):  # type: ignore[no-untyped-def]
    """Circles/spheres: ``value[i, index[b]]`` etc. for every point ``i`` and ball ``b``."""
    n, dim = q.shape
    for i in range(n):
        for b in range(center.shape[0]):
            col = index[b]
            r2 = (q[i, 0] - center[b, 0]) * (q[i, 0] - center[b, 0])
            for k in range(1, dim):
                r2 = r2 + (q[i, k] - center[b, k]) * (q[i, k] - center[b, k])
            r = math.sqrt(r2)
            ok = r > _TINY
            value[i, col] = r - radius[b]
            for k in range(dim):
                nk = (q[i, k] - center[b, k]) / r if ok else (1.0 if k == 0 else 0.0)
                normal[i, col, k] = nk
                nearest[i, col, k] = center[b, k] + radius[b] * nk
            if want_hess:
                inv = 1.0 / r if ok else 0.0
                for a in range(dim):
                    for c in range(dim):
                        eye = 1.0 if a == c else 0.0
                        hess[i, col, a, c] = (eye - normal[i, col, a] * normal[i, col, c]) * inv


@kernel
def rings(q, seg, valid, index, close, use_close, value, normal, nearest, hess, want_hess):  # type: ignore[no-untyped-def]
    """Polygons/rectangles (``seg (9, P, W)``), as ``packed._ring_pairs``; ``close`` culls."""
    n = q.shape[0]
    p_count, width = seg.shape[1], seg.shape[2]
    for i in range(n):
        qx, qy = q[i, 0], q[i, 1]
        for p in range(p_count):
            if use_close and not close[i, p]:
                continue
            best, kbest = np.inf, 0
            tb, exb, eyb = 0.0, 0.0, 0.0
            count = 0
            for s in range(width):
                wx = qx - seg[0, p, s]
                wy = qy - seg[1, p, s]
                t = (wx * seg[2, p, s] + wy * seg[3, p, s]) * seg[4, p, s]
                t = max(t, 0.0)
                t = min(t, 1.0)
                ex = wx - t * seg[2, p, s]
                ey = wy - t * seg[3, p, s]
                d2 = ex * ex + ey * ey
                if d2 < best:
                    best, kbest, tb, exb, eyb = d2, s, t, ex, ey
                if valid[p, s] and ((wy < 0.0) != (seg[7, p, s] > qy)) and (wx < wy * seg[8, p, s]):
                    count += 1
            col = index[p]
            dist = math.sqrt(exb * exb + eyb * eyb)
            sign = -1.0 if count & 1 else 1.0
            radial = (tb <= 0.0 or tb >= 1.0) and dist > _TINY
            scale = sign / max(dist, _TINY)
            nx = exb * scale if radial else seg[5, p, kbest]
            ny = eyb * scale if radial else seg[6, p, kbest]
            val = sign * dist
            value[i, col] = val
            normal[i, col, 0] = nx
            normal[i, col, 1] = ny
            nearest[i, col, 0] = seg[0, p, kbest] + tb * seg[2, p, kbest]
            nearest[i, col, 1] = seg[1, p, kbest] + tb * seg[3, p, kbest]
            if want_hess:
                inv = 1.0 / val if (radial and abs(val) > _TINY) else 0.0
                hess[i, col, 0, 0] = (1.0 - nx * nx) * inv
                hess[i, col, 0, 1] = (0.0 - nx * ny) * inv
                hess[i, col, 1, 0] = (0.0 - ny * nx) * inv
                hess[i, col, 1, 1] = (1.0 - ny * ny) * inv


@kernel
def boxes(q, center, half, index, close, use_close, value, normal, nearest, hess, want_hess):  # type: ignore[no-untyped-def]
    """Axis-aligned 3-D boxes, as ``packed._box_pairs``."""
    n = q.shape[0]
    a = np.empty(3)
    sign = np.empty(3)
    for i in range(n):
        for b in range(center.shape[0]):
            if use_close and not close[i, b]:
                continue
            col = index[b]
            out2 = 0.0
            face = 0
            for k in range(3):
                rel = q[i, k] - center[b, k]
                sign[k] = 1.0 if rel >= 0.0 else -1.0
                a[k] = abs(rel) - half[b, k]
                if a[k] > a[face]:
                    face = k
                pos = max(a[k], 0.0)
                out2 += pos * pos
            outv = math.sqrt(out2)
            outside = outv > 0.0
            value[i, col] = outv if outside else a[face]
            for k in range(3):
                if outside:
                    normal[i, col, k] = max(a[k], 0.0) * sign[k] / outv
                else:
                    normal[i, col, k] = sign[k] if k == face else 0.0
                lo, hi = center[b, k] - half[b, k], center[b, k] + half[b, k]
                nearest[i, col, k] = min(max(q[i, k], lo), hi)
            if not outside:
                nearest[i, col, face] = center[b, face] + sign[face] * half[b, face]
            if want_hess:
                inv = 1.0 / outv if (outside and outv > _TINY) else 0.0
                for r in range(3):
                    for c in range(3):
                        m = 1.0 if (r == c and a[c] > 0.0) else 0.0
                        hess[i, col, r, c] = (m - normal[i, col, r] * normal[i, col, c]) * inv


@kernel
def box_fill(q, lo, hi, fill, cutoff, value, normal, nearest, close):  # type: ignore[no-untyped-def]
    """``PackedObstacles._box_fill``: bounding-box distances of every pair.

    Writes value, normal and nearest point of the box into the columns ``j`` with
    ``fill[j]`` (every kind but balls) and ``close[i, j] = box distance ≤ cutoff``.
    """
    n, dim = q.shape
    rel = np.empty(dim)
    for i in range(n):
        for j in range(lo.shape[0]):
            for k in range(dim):
                rel[k] = q[i, k] - min(max(q[i, k], lo[j, k]), hi[j, k])
            s = rel[0] * rel[0]
            if dim == 3:  # numpy's einsum adds the three squares in this order
                s = (s + rel[2] * rel[2]) + rel[1] * rel[1]
            else:
                for k in range(1, dim):
                    s = s + rel[k] * rel[k]
            v = math.sqrt(s)
            close[i, j] = v <= cutoff
            if fill[j]:
                den = max(v, _TINY)
                value[i, j] = v
                for k in range(dim):
                    normal[i, j, k] = rel[k] / den
                    nearest[i, j, k] = q[i, k] - rel[k]
