"""The packed obstacle set: every obstacle of a world in a few arrays.

The per-shape classes of :mod:`sandbox.core.geometry` describe one obstacle each
and are what scenarios build; evaluating them one by one costs a Python dispatch
and a dozen small numpy calls per obstacle.  :class:`PackedObstacles` holds the
same obstacles by kind instead:

- **balls** (circles, spheres): one ``(B, dim)`` array of centres and ``(B,)`` radii;
- **rings** (rectangles, polygons, rounded polygons): their boundary segments,
  one row per obstacle padded to a bucket width (a power of two, so a 4-edge
  rectangle and a 70-edge rounded polygon do not share one padded width);
- **boxes** (axis-aligned, 3-D): ``(K, 3)`` centres and half sizes.

One vectorised kernel per kind answers every (point, obstacle) pair at once with
the same formulas as the shapes (value, outward normal, nearest point and Hessian
of the signed distance, see :mod:`sandbox.core.geometry.shapes2d`), so results agree with
:func:`~sandbox.core.geometry.stack_distances` of the shapes to rounding.
A moving obstacle moves by :meth:`PackedObstacles.translated`: new coordinate
arrays, no shape rebuilt.

``cutoff`` is the hot-path hint of the shapes: pairs farther than ``cutoff`` from an
obstacle's bounding box may be answered with the box distance (a lower bound
``> cutoff``), the box's normal and nearest point and a zero Hessian.  Balls are
always exact (their kernel is as cheap as the box test); rings and boxes are
culled only when the batch is large enough for it to pay.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sandbox.core.compiled import numba_enabled
from sandbox.core.geometry import packed_compiled
from sandbox.core.geometry.kernels import _TINY, Distance, check_cutoff
from sandbox.core.types import Array, BoolArray

__all__ = ["PackedObstacles"]

IntArray = npt.NDArray[np.intp]

#: Pair-segment products below this are evaluated exactly, without the box cull.
_CULL_FROM = 1 << 14
#: Pair-segment products per kernel pass (keeps work arrays in cache).
_CHUNK = 1 << 16
_NO_HESSIAN = np.zeros((1, 1, 1, 1))
_NO_CLOSE = np.zeros((1, 1), dtype=bool)
#: Segment-row layout of a ring bucket: start, direction, 1/|d|², normal, end y, slope.
_AX, _AY, _DX, _DY, _IL2, _NX, _NY, _BY, _SLOPE = range(9)


@dataclass(frozen=True)
class _Balls:
    index: IntArray  # (B,) obstacle column
    center: Array  # (B, dim)
    radius: Array  # (B,)


@dataclass(frozen=True)
class _Rings:
    index: IntArray  # (P,) obstacle column
    seg: Array  # (9, P, W) rows as _AX.._SLOPE; padding repeats a row's first segment
    valid: BoolArray  # (P, W) False on padding


@dataclass(frozen=True)
class _Boxes:
    index: IntArray  # (K,)
    center: Array  # (K, 3)
    half: Array  # (K, 3)


def _ring_rows(seg7: Array, width: int) -> tuple[Array, BoolArray]:
    """A shape's ``(7, S)`` segment table as ``(9, width)`` bucket rows."""
    s = seg7.shape[1]
    rows = np.empty((9, width))
    rows[:7, :s] = seg7
    rows[:7, s:] = seg7[:, :1]
    rows[_BY] = rows[_AY] + rows[_DY]
    rows[_SLOPE] = rows[_DX] / np.where(rows[_DY] != 0.0, rows[_DY], 1.0)
    valid = np.zeros(width, dtype=bool)
    valid[:s] = True
    return rows, valid


def _empty(n: int, m: int, dim: int, hessian: bool) -> Distance:
    return Distance(
        np.empty((n, m)),
        np.empty((n, m, dim)),
        np.empty((n, m, dim)),
        np.zeros((n, m, dim, dim)) if hessian else None,
    )


def _proj_over(normal: Array, inv: Array) -> Array:
    """``(I − n nᵀ)·inv`` for ``(..., dim)`` normals and ``(...)`` factors."""
    dim = normal.shape[-1]
    proj = np.eye(dim) - normal[..., :, None] * normal[..., None, :]
    return proj * inv[..., None, None]


@dataclass(frozen=True)
class PackedObstacles:
    """``M`` obstacles by kind; column ``j`` of every answer is obstacle ``j``.

    Build with :meth:`from_shapes`.  Attributes: ``dim``, ``m``, the bounding boxes
    ``lo``/``hi`` ``(M, dim)`` and ``reference`` ``(M, dim)`` (the point a motion
    moves: a centre or a polygon's area centroid).
    """

    dim: int
    m: int
    lo: Array
    hi: Array
    reference: Array
    balls: _Balls | None
    rings: tuple[_Rings, ...]
    boxes: _Boxes | None

    # -- construction ------------------------------------------------------

    @classmethod
    def from_shapes(cls, shapes: Sequence[object], dim: int) -> PackedObstacles:
        """Pack circles, spheres, rectangles, polygons and boxes (any order).

        Each shape says how it is packed by its ``PACK`` kind (``"ball"``, ``"ring"``
        or ``"box"``, see :class:`~sandbox.core.geometry.base.BaseShape`).
        """
        kinds: dict[str, list[int]] = {"ball": [], "ring": [], "box": []}
        for j, s in enumerate(shapes):
            if getattr(s, "dim", dim) != dim:
                raise ValueError(f"shape {s!r} has dim {getattr(s, 'dim', '?')}, points have {dim}")
            kind = kinds.get(getattr(s, "PACK", ""))
            if kind is None:
                raise TypeError(f"cannot pack shape {s!r}")
            kind.append(j)
        ball_i, ring_i, box_i = kinds["ball"], kinds["ring"], kinds["box"]
        m = len(shapes)
        boxes_lohi = [s.bounds() for s in shapes]  # type: ignore[attr-defined]
        lo = np.array([b[0] for b in boxes_lohi], dtype=np.float64).reshape(m, dim)
        hi = np.array([b[1] for b in boxes_lohi], dtype=np.float64).reshape(m, dim)
        ref = np.array([s.reference for s in shapes], dtype=np.float64).reshape(m, dim)  # type: ignore[attr-defined]
        balls = None
        if ball_i:
            balls = _Balls(
                np.array(ball_i, dtype=np.intp),
                np.array([shapes[j]._c for j in ball_i], dtype=np.float64),  # type: ignore[attr-defined]
                np.array([shapes[j].radius for j in ball_i], dtype=np.float64),  # type: ignore[attr-defined]
            )
        buckets: dict[int, list[int]] = {}
        for j in ring_i:
            s = shapes[j]._seg.shape[1]  # type: ignore[attr-defined]
            buckets.setdefault(1 << max(0, math.ceil(math.log2(s))), []).append(j)
        rings = []
        for width, members in sorted(buckets.items()):
            parts = [_ring_rows(shapes[j]._seg, width) for j in members]  # type: ignore[attr-defined]
            seg = np.stack([p[0] for p in parts], axis=1)
            valid = np.stack([p[1] for p in parts])
            rings.append(_Rings(np.array(members, dtype=np.intp), seg, valid))
        boxes = None
        if box_i:
            boxes = _Boxes(
                np.array(box_i, dtype=np.intp),
                np.array([shapes[j]._c for j in box_i], dtype=np.float64),  # type: ignore[attr-defined]
                np.array([shapes[j]._h for j in box_i], dtype=np.float64),  # type: ignore[attr-defined]
            )
        return cls(dim, m, lo, hi, ref, balls, tuple(rings), boxes)

    def translated(self, offsets: Array) -> PackedObstacles:
        """The set with obstacle ``j`` moved by ``offsets[j]`` (``(M, dim)``)."""
        off = np.asarray(offsets, dtype=np.float64).reshape(self.m, self.dim)
        balls = self.balls
        if balls is not None:
            balls = _Balls(balls.index, balls.center + off[balls.index], balls.radius)
        rings = []
        for r in self.rings:
            seg = r.seg.copy()
            o = off[r.index]
            seg[_AX] += o[:, :1]
            seg[_AY] += o[:, 1:2]
            seg[_BY] += o[:, 1:2]
            rings.append(_Rings(r.index, seg, r.valid))
        boxes = self.boxes
        if boxes is not None:
            boxes = _Boxes(boxes.index, boxes.center + off[boxes.index], boxes.half)
        return PackedObstacles(
            self.dim,
            self.m,
            self.lo + off,
            self.hi + off,
            self.reference + off,
            balls,
            tuple(rings),
            boxes,
        )

    # -- queries ------------------------------------------------------------

    def distance(
        self, points: Array, *, hessian: bool = False, cutoff: float | None = None
    ) -> Distance:
        """Signed distances of ``(N, dim)`` points to every obstacle, ``(N, M, ...)``."""
        q = np.asarray(points, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != self.dim:
            raise ValueError(f"points must have shape (N, {self.dim}), got {q.shape}")
        n = q.shape[0]
        out = _empty(n, self.m, self.dim, hessian)
        if self.m == 0:
            return out
        close: BoolArray | None = None
        if cutoff is not None:
            cutoff = check_cutoff(cutoff)
            if not self.exact_for(n):
                close = self._box_fill(q, cutoff, hessian, out)
        if numba_enabled():
            self._compiled(q, hessian, out, close)
            return out
        if self.balls is not None:
            self._balls(q, hessian, out)
        for r in self.rings:
            self._rings(q, r, hessian, out, None if close is None else close[:, r.index])
        if self.boxes is not None:
            sub = None if close is None else close[:, self.boxes.index]
            self._boxes(q, self.boxes, hessian, out, sub)
        return out

    def _compiled(self, q: Array, hessian: bool, out: Distance, close: BoolArray | None) -> None:
        """The kernels of :mod:`sandbox.core.geometry.packed_compiled`, straight into ``out``."""
        hess = out.hessian if out.hessian is not None else _NO_HESSIAN
        use = close is not None
        b = self.balls
        if b is not None:
            packed_compiled.balls(
                q, b.center, b.radius, b.index, out.value, out.normal, out.nearest, hess, hessian
            )
        for r in self.rings:
            sub = close[:, r.index] if close is not None else _NO_CLOSE
            packed_compiled.rings(
                q, r.seg, r.valid, r.index, sub, use,
                out.value, out.normal, out.nearest, hess, hessian,
            )  # fmt: skip
        x = self.boxes
        if x is not None:
            sub = close[:, x.index] if close is not None else _NO_CLOSE
            packed_compiled.boxes(
                q, x.center, x.half, x.index, sub, use,
                out.value, out.normal, out.nearest, hess, hessian,
            )  # fmt: skip

    def exact_for(self, n: int) -> bool:
        """True if :meth:`distance` of ``n`` points is exact whatever the ``cutoff``."""
        return n * self._pair_cost() <= _CULL_FROM

    def _pair_cost(self) -> int:
        cost = self.__dict__.get("_cost")
        if cost is None:  # shapes are fixed once packed: count once
            cost = sum(r.seg.shape[1] * r.seg.shape[2] for r in self.rings)
            cost += 0 if self.boxes is None else 3 * self.boxes.index.size
            object.__setattr__(self, "_cost", cost)
        return cost  # type: ignore[no-any-return]

    def _box_fill(self, q: Array, cutoff: float, hessian: bool, out: Distance) -> BoolArray:
        """Box distances into ``out`` for non-ball columns; ``(N, M)`` pairs within cutoff."""
        if numba_enabled():
            close = np.empty((q.shape[0], self.m), dtype=bool)
            packed_compiled.box_fill(
                q, self.lo, self.hi, self._fill_columns(), cutoff,
                out.value, out.normal, out.nearest, close,
            )  # fmt: skip
            return close
        rel = q[:, None, :] - np.clip(q[:, None, :], self.lo[None], self.hi[None])
        value = np.sqrt(np.einsum("nmk,nmk->nm", rel, rel))
        normal = rel / np.maximum(value, _TINY)[..., None]
        cols = np.ones(self.m, dtype=bool)
        if self.balls is not None:
            cols[self.balls.index] = False
        out.value[:, cols] = value[:, cols]
        out.normal[:, cols] = normal[:, cols]
        out.nearest[:, cols] = (q[:, None, :] - rel)[:, cols]
        return value <= cutoff

    def _fill_columns(self) -> BoolArray:
        """``(M,)``: the columns :meth:`_box_fill` answers (every kind but balls)."""
        cols = self.__dict__.get("_fill")
        if cols is None:
            cols = np.ones(self.m, dtype=bool)
            if self.balls is not None:
                cols[self.balls.index] = False
            object.__setattr__(self, "_fill", cols)
        return cols  # type: ignore[no-any-return]

    def _balls(self, q: Array, hessian: bool, out: Distance) -> None:
        b = self.balls
        assert b is not None
        rel = q[:, None, :] - b.center[None]
        r2 = rel[..., 0] * rel[..., 0]
        for k in range(1, self.dim):
            r2 = r2 + rel[..., k] * rel[..., k]
        r = np.sqrt(r2)
        ok = r > _TINY
        normal = np.zeros_like(rel)
        normal[..., 0] = 1.0
        np.divide(rel, r[..., None], out=normal, where=ok[..., None])
        idx = b.index
        out.value[:, idx] = r - b.radius
        out.normal[:, idx] = normal
        out.nearest[:, idx] = b.center + b.radius[:, None] * normal
        if hessian:
            assert out.hessian is not None
            inv = np.divide(1.0, r, out=np.zeros_like(r), where=ok)
            out.hessian[:, idx] = _proj_over(normal, inv)

    def _rings(
        self, q: Array, r: _Rings, hessian: bool, out: Distance, close: BoolArray | None
    ) -> None:
        if close is None:
            n = q.shape[0]
            step = max(1, _CHUNK // r.seg[0].size)
            for s in range(0, n, step):
                qv = q[s : s + step].T[:, :, None, None]
                answer = _ring_pairs(qv, r.seg[:, None], r.valid, hessian)
                _scatter(out, (slice(s, s + step), r.index), answer)
            return
        pi, oi = np.nonzero(close)
        width = r.seg.shape[2]
        step = max(1, _CHUNK // width)
        for s in range(0, pi.size, step):
            a, o = pi[s : s + step], oi[s : s + step]
            qv = q[a].T[:, :, None]
            _scatter(out, (a, r.index[o]), _ring_pairs(qv, r.seg[:, o], r.valid[o], hessian))

    def _boxes(
        self, q: Array, b: _Boxes, hessian: bool, out: Distance, close: BoolArray | None
    ) -> None:
        n, k = q.shape[0], b.index.size
        if close is None:
            pi = np.repeat(np.arange(n), k)
            oi = np.tile(np.arange(k), n)
        else:
            pi, oi = np.nonzero(close)
        if pi.size == 0:
            return
        _scatter(out, (pi, b.index[oi]), _box_pairs(q[pi], b.center[oi], b.half[oi], hessian))


def _scatter(
    out: Distance, at: tuple[object, object], answer: tuple[Array, Array, Array, Array | None]
) -> None:
    """Write a kernel's ``(value, normal, nearest, hessian)`` into ``out[at]``."""
    value, normal, nearest, hess = answer
    out.value[at] = value  # type: ignore[index]
    out.normal[at] = normal  # type: ignore[index]
    out.nearest[at] = nearest  # type: ignore[index]
    if hess is not None:
        assert out.hessian is not None
        out.hessian[at] = hess  # type: ignore[index]


def _ring_pairs(
    qv: Array, seg: Array, valid: BoolArray, hessian: bool
) -> tuple[Array, Array, Array, Array | None]:
    """Exact signed distances of points to rings (closed polylines, interior left).

    The nearest segment gives the value; even-odd ray casting its sign.  The
    normal is the edge normal where the nearest point is inside an edge, else
    radial from the nearest vertex, with Hessian ``(I − n nᵀ)/d`` there and 0 on
    an edge.

    ``qv`` is ``(2, ..., 1)`` and broadcasts against the segment rows ``seg[i]``
    (``(..., W)``); the answers have the broadcast shape without ``W``.
    """
    w = qv - seg[_AX : _AY + 1]
    direction = seg[_DX : _DY + 1]
    t = (w * direction).sum(axis=0)
    t *= seg[_IL2]
    np.maximum(t, 0.0, out=t)
    np.minimum(t, 1.0, out=t)
    e = w - t * direction
    width = t.shape[-1]
    k = (e * e).sum(axis=0).argmin(axis=-1)
    lead = k.shape
    flat = k.ravel() + width * np.arange(k.size)
    # Even-odd ray casting (pnpoly); the sign of qy − ay is exactly that of the
    # comparison ay > qy, so w is reused.
    crosses = (w[1] < 0.0) != (seg[_BY] > qv[1])
    crosses &= w[0] < w[1] * seg[_SLOPE]
    crosses &= valid
    inside = (crosses.sum(axis=-1) & 1).ravel() == 1
    tk = t.take(flat)
    ek = e.reshape(2, -1)[:, flat]
    segk = seg.reshape(9, -1)[:, flat % seg[0].size]
    dist = np.sqrt((ek * ek).sum(axis=0))
    sign = np.where(inside, -1.0, 1.0)
    radial = ((tk <= 0.0) | (tk >= 1.0)) & (dist > _TINY)
    scale = sign / np.maximum(dist, _TINY)
    normal = np.where(radial, ek * scale, segk[_NX : _NY + 1]).T
    value = sign * dist
    nearest = (segk[_AX : _AY + 1] + tk * segk[_DX : _DY + 1]).T
    hess = None
    if hessian:
        ok = radial & (np.abs(value) > _TINY)
        inv = np.divide(1.0, value, out=np.zeros_like(value), where=ok)
        hess = _proj_over(normal, inv).reshape(*lead, 2, 2)
    return value.reshape(lead), normal.reshape(*lead, 2), nearest.reshape(*lead, 2), hess


def _box_pairs(
    q: Array, center: Array, half: Array, hessian: bool
) -> tuple[Array, Array, Array, Array | None]:
    """Distance of point ``q[i]`` to axis-aligned box ``i`` (conventions: :class:`~.shapes3d.Box`)."""
    n = q.shape[0]
    rows = np.arange(n)
    rel = q - center
    sign = np.where(rel >= 0.0, 1.0, -1.0)
    a = np.abs(rel) - half
    pos = np.maximum(a, 0.0)
    outv = np.sqrt(np.einsum("ij,ij->i", pos, pos))
    outside = outv > 0.0
    face = a.argmax(axis=1)
    value = np.where(outside, outv, a[rows, face])
    normal = np.zeros_like(q)
    normal[rows, face] = sign[rows, face]
    normal[outside] = (pos * sign)[outside] / outv[outside, None]
    nearest = np.clip(q, center - half, center + half)
    ins = np.flatnonzero(~outside)
    f = face[ins]
    nearest[ins, f] = center[ins, f] + sign[ins, f] * half[ins, f]
    hess = None
    if hessian:
        curved = outside & (outv > _TINY)
        inv = np.divide(1.0, outv, out=np.zeros_like(outv), where=curved)
        mask = np.eye(3) * (a > 0.0)[:, None, :]
        hess = (mask - normal[:, :, None] * normal[:, None, :]) * inv[:, None, None]
    return value, normal, nearest, hess
