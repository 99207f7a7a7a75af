"""Kink minima of the composite potential: local minima where ``∇P`` jumps.

The clearance of one polygon is a minimum over its edges; on its medial axis
(behind a sharp concave corner) it is not differentiable and ``P = Pa + Pr(d)``
has a V-shaped valley.  :func:`kink_minima` descends from the seeds Newton gave up
on (see :mod:`sandbox.core.analysis.stationary.search`) by two-sided gradient sampling.

All seeds descend at once, one array per quantity; a seed leaves the batch as soon
as it converged, met another or left the repelling regions.  One iteration is two
field evaluations (the trial points, then the side samples of the seeds that moved)
and two steps of per-seed arithmetic, :func:`plan_step` and :func:`accept_step`.
Those are numpy here (the reference) and compiled loops in
:mod:`sandbox.core.analysis.stationary.kinks_compiled` when
:func:`sandbox.core.compiled.numba_enabled`; both perform the same floating-point
operations in the same order, so the descent is the same to the last bit on either
path.  The cell helpers both use, :func:`first_rows` and :func:`near_known`, live in
:mod:`sandbox.core.analysis.stationary.cells` (re-exported here).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary import kinks_compiled
from sandbox.core.analysis.stationary.cells import IntArray, first_rows, near_known
from sandbox.core.compiled import numba_enabled
from sandbox.core.types import Array, BoolArray

__all__ = [
    "accept_step",
    "active_firsts",
    "dedupe",
    "descend",
    "directions",
    "first_cells",
    "first_rows",
    "kink_minima",
    "near_known",
    "plan_step",
    "search_length",
    "side_points",
]


def search_length(field: PotentialField) -> float:
    """``ℓ = min(D, shortest side of the bounds)``: the searches' length unit.

    Step caps, merge tolerances and sampling radii scale with ``ℓ``, not with
    ``D`` alone: a repelling range far larger than the workspace (``D = 1000``)
    must not make every step and tolerance span the whole scene.
    """
    lo, hi = field.bounds
    side = float(np.min(np.asarray(hi, float) - np.asarray(lo, float)))
    return min(field.D, side) if side > 0.0 else field.D


def directions(dim: int) -> Array:
    if dim == 2:
        a = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
        return np.stack([np.cos(a), np.sin(a)], axis=1)
    grid = np.stack(np.meshgrid(*[[-1.0, 0.0, 1.0]] * 3, indexing="ij"), -1).reshape(-1, 3)
    grid = grid[np.any(grid != 0.0, axis=1)]
    return grid / np.linalg.norm(grid, axis=1, keepdims=True)


def first_cells(q: Array, size: float) -> IntArray:
    """``first_rows(np.round(q / size).astype(np.int64))``: one point per cell of side
    ``size`` (the first in index order); compiled when numba is available."""
    if numba_enabled():
        return kinks_compiled.first_cells(q, size)  # type: ignore[no-any-return]
    return first_rows(np.round(q / size).astype(np.int64))


def _unit(x: Array) -> Array:
    return x / np.maximum(np.linalg.norm(x, axis=1, keepdims=True), 1e-300)


def side_points(points: Array, grads: Array, e: Array) -> Array:
    """``points ± e·∇P/‖∇P‖`` stacked ``(2N, dim)``: one sample on each side of a kink."""
    step = e[:, None] * _unit(grads)
    return np.concatenate([points + step, points - step])


def active_firsts(q: Array, merge: float, active: BoolArray) -> IntArray:
    """The active seeds, one per cell ``round(q/merge)`` (the first in index order).

    The others leave ``active``: they met an earlier seed and follow the same valley
    to the same end.  One ``lexsort``, so linear-logarithmic in the number of seeds.
    """
    idx = np.flatnonzero(active)
    first = first_rows(np.round(q[idx] / merge).astype(np.int64))
    if first.size < idx.size:
        active[idx] = False
        idx = idx[first]
        active[idx] = True
    return idx


def plan_step(
    q: Array,
    g: Array,
    gp: Array,
    gm: Array,
    alpha: Array,
    known: Array,
    scale: float,
    near: float,
    merge: float,
    active: BoolArray,
    kink: BoolArray,
) -> tuple[Array, Array, Array]:
    """The active seeds that move this step: ``(j, trial points, ‖w‖)``.

    Drops the seeds that met an earlier one (the same cell of side ``merge``: they
    follow the same valley to the same end), those at a smooth stationary point
    (``‖∇P‖ ≤ 1e-6·scale`` or within ``near`` of a ``known`` one), and marks those
    where the minimum-norm point ``w`` of the two side gradients vanishes as kinks
    (``active``/``kink`` in place).
    """
    idx = active_firsts(q, merge, active)
    gn = np.linalg.norm(g[idx], axis=1)
    smooth_min = gn <= 1e-6 * scale  # a smooth stationary point: Newton's business
    if known.shape[0]:
        smooth_min |= near_known(q[idx], known, near)
    active[idx[smooth_min]] = False
    idx, gn = idx[~smooth_min], gn[~smooth_min]
    # Minimum-norm point of the segment between the two side gradients.
    a_, b_ = gp[idx], gm[idx]
    diff = b_ - a_
    dd = np.einsum("ij,ij->i", diff, diff)
    t = np.clip(-np.einsum("ij,ij->i", a_, diff) / np.maximum(dd, 1e-300), 0.0, 1.0)
    w = a_ + t[:, None] * diff
    wn = np.linalg.norm(w, axis=1)
    # w ≈ 0 while ∇P is not: both sides of the kink push against each other.
    fine = wn <= 1e-7 * gn
    kink[idx[fine]] = True
    active[idx[fine]] = False
    mv = ~fine
    j = idx[mv]
    trial = q[j] - alpha[j, None] * (w[mv] / wn[mv, None])
    return j, trial, wn[mv]


def accept_step(
    q: Array,
    P: Array,
    g: Array,
    alpha: Array,
    eps: Array,
    active: BoolArray,
    kink: BoolArray,
    j: IntArray,
    trial: Array,
    wn: Array,
    tv: Array,
    tg: Array,
    tc: Array,
    eps_end: float,
    D: float,
) -> tuple[IntArray, Array]:
    """Armijo test of the trial steps; ``(seeds to resample, their side points)``.

    Accepted steps grow ``α`` by 1.5, rejected ones halve it; when ``α`` falls
    below ``ε/100`` the side samples are too far apart to describe the kink there
    and ``ε`` is halved (the seed ends as a kink once ``ε < eps_end``).  A seed
    whose accepted step left the repelling regions is going to the goal.
    """
    ok = (tv < P[j] - 1e-4 * alpha[j] * wn) & (tc > 0.0)
    acc = j[ok]
    q[acc], P[acc], g[acc] = trial[ok], tv[ok], tg[ok]
    alpha[acc] *= 1.5
    rej = j[~ok]
    alpha[rej] *= 0.5
    # Steps far below ε fail: the samples are too far apart to describe the
    # kink here; sample closer.
    stuck = rej[alpha[rej] < 1e-2 * eps[rej]]
    eps[stuck] *= 0.5
    alpha[stuck] = eps[stuck]
    ended = stuck[eps[stuck] < eps_end]
    kink[ended] = True
    active[ended] = False
    gone = tc[ok] >= D  # left the repelling regions: going to the goal
    active[acc[gone]] = False
    upd = np.concatenate([acc, stuck])
    return upd, side_points(q[upd], g[upd], eps[upd])


def _steps(compiled: bool | None) -> tuple[object, object]:
    use = numba_enabled() if compiled is None else compiled
    if use:
        return kinks_compiled.plan_step, kinks_compiled.accept_step
    return plan_step, accept_step


def kink_minima(
    field: PotentialField,
    q0: Array,
    scale: float,
    known: Array,
    iters: int = 200,
    *,
    compiled: bool | None = None,
    progress: Callable[[float], None] | None = None,
) -> Array:
    """Kink minima reached by a descent from ``q0`` (two-sided gradient sampling).

    Each step samples ``∇P`` at ``q ± ε·∇P/‖∇P‖``; astride a kink the two samples
    come from its two sides and the minimum-norm point ``w`` of the segment between
    them points along the kink's valley (the gradient-sampling direction).  Steps ``−α·w/‖w‖``
    with an Armijo test on ``P``; when the steps fail far below ``ε`` the samples
    are too far apart and ``ε`` is halved.  A point where ``w`` vanishes (or ``ε``
    falls below ``1e-9·ℓ``) while ``‖∇P‖`` does not is kept if ``P`` is larger on
    two small spheres of directions around it (radii ``1e-4·ℓ`` and ``1e-2·ℓ``).
    Points coming within ``ℓ/20`` of a ``known`` smooth stationary point stop (a
    smooth minimum attracts a descent slowly, and Newton has it already).

    ``compiled``: force the numpy (``False``) or compiled (``True``) steps; by
    default compiled when numba is available.  ``progress`` gets the share of
    seeds that stopped, after every step.
    """
    ell = search_length(field)
    if q0.shape[0] == 0:
        return q0
    q, kink = descend(field, q0, scale, known, iters, compiled=compiled, progress=progress)
    cand = q[kink]
    if cand.shape[0] == 0:
        return cand
    cand = dedupe(cand, 1e-4 * ell)
    dirs = directions(field.dim)
    base = field.potential(cand)
    keep = np.ones(cand.shape[0], dtype=bool)
    for r in (1e-4 * ell, 1e-2 * ell):
        ring = (cand[:, None, :] + r * dirs[None, :, :]).reshape(-1, field.dim)
        around = field.potential(ring).reshape(cand.shape[0], -1)
        keep &= np.all(around >= base[:, None] - 1e-12 * np.abs(base[:, None]), axis=1)
    cand = cand[keep]
    d = field.clearance(cand)
    return cand[(d > 0.0) & (d < field.D)]


def descend(
    field: PotentialField,
    q0: Array,
    scale: float,
    known: Array,
    iters: int = 200,
    *,
    compiled: bool | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[Array, BoolArray]:
    """The descent of :func:`kink_minima`: final points and which ended as kinks.

    ``q0`` is thinned to one seed per cell of side ``ℓ/8`` first.
    """
    ell = search_length(field)
    plan, accept = _steps(compiled)
    h = ell / 8.0
    q = q0[first_rows(np.round(q0 / h).astype(np.int64))].copy()
    n = q.shape[0]
    known = np.ascontiguousarray(known, dtype=float).reshape(-1, q.shape[1])

    def gradients(points: Array) -> Array:
        return field.values(points)[1]

    P, g, _ = field.values(q)
    eps = np.full(n, 0.05 * ell)
    alpha = np.full(n, 0.05 * ell)
    gs = gradients(side_points(q, g, eps))
    gp, gm = gs[:n].copy(), gs[n:].copy()
    active = np.isfinite(P)
    kink = np.zeros(n, dtype=bool)
    merge = 1e-3 * ell
    near, eps_end = ell / 20.0, 1e-9 * ell
    for _ in range(iters):
        j, trial, wn = plan(q, g, gp, gm, alpha, known, scale, near, merge, active, kink)  # type: ignore[operator]
        if j.size == 0:  # every active seed stopped
            break
        tv, tg, tc = field.values(trial)
        upd, sides = accept(  # type: ignore[operator]
            q, P, g, alpha, eps, active, kink, j, trial, wn, tv, tg, tc, eps_end, field.D
        )
        if upd.size:
            gs = gradients(sides)
            gp[upd], gm[upd] = gs[: upd.size], gs[upd.size :]
        if progress is not None:
            progress(1.0 - np.count_nonzero(active) / max(n, 1))
    return q, kink


def dedupe(pts: Array, tol: float) -> Array:
    """``pts`` thinned greedily: a point is kept if it lies over ``10·tol`` from every
    point kept before it (first merged to one per cell of side ``tol``).

    The kept points are hashed into cells of side ``10·tol``, so each point is
    compared with the kept ones of its ``3^dim`` neighbouring cells only.
    """
    if pts.shape[0] == 0:
        return pts
    keys = np.round(pts / max(tol, 1e-300)).astype(np.int64)
    cand = pts[first_rows(keys)]
    radius = 10.0 * tol
    cells = np.floor(cand / max(radius, 1e-300)).astype(np.int64)
    offsets = np.stack(np.meshgrid(*[[-1, 0, 1]] * cand.shape[1], indexing="ij"), -1).reshape(
        -1, cand.shape[1]
    )
    grid: dict[tuple[int, ...], list[int]] = {}
    kept: list[int] = []
    for i, p in enumerate(cand):
        c = cells[i]
        near = [k for o in offsets for k in grid.get(tuple((c + o).tolist()), ())]
        if near and not np.all(np.linalg.norm(cand[near] - p, axis=1) > radius):
            continue
        grid.setdefault(tuple(c.tolist()), []).append(i)
        kept.append(i)
    return cand[kept].copy()
