"""Kink minima of the composite potential: local minima where ``∇P`` jumps.

The clearance of one polygon is a minimum over its edges; on its medial axis
(behind a sharp concave corner) it is not differentiable and ``P = Pa + Pr(d)``
has a V-shaped valley.  :func:`kink_minima` descends from the seeds Newton gave up
on (see :mod:`sandbox.core.analysis.stationary`) by two-sided gradient sampling.
"""

from __future__ import annotations

import numpy as np

from sandbox.core.analysis.field import PotentialField
from sandbox.core.types import Array

__all__ = ["dedupe", "directions", "kink_minima", "search_length"]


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


def kink_minima(
    field: PotentialField, q0: Array, scale: float, known: Array, iters: int = 200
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
    """
    ell = search_length(field)
    if q0.shape[0] == 0:
        return q0
    h = ell / 8.0
    _, first = np.unique(np.round(q0 / h).astype(np.int64), axis=0, return_index=True)
    q = q0[np.sort(first)].copy()
    n = q.shape[0]

    def unit(x: Array) -> Array:
        return x / np.maximum(np.linalg.norm(x, axis=1, keepdims=True), 1e-300)

    def sides(points: Array, grads: Array, e: Array) -> tuple[Array, Array]:
        """``∇P`` at ``points ± e·∇P/‖∇P‖``: one sample on each side of a kink."""
        step = e[:, None] * unit(grads)
        gs = field.sample(np.concatenate([points + step, points - step])).total.gradient
        return gs[: points.shape[0]], gs[points.shape[0] :]

    s = field.sample(q)
    P, g = s.total.value.copy(), s.total.gradient.copy()
    eps = np.full(n, 0.05 * ell)
    alpha = np.full(n, 0.05 * ell)
    gp, gm = sides(q, g, eps)
    active = np.isfinite(P)
    kink = np.zeros(n, dtype=bool)
    merge = 1e-3 * ell
    for _ in range(iters):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        # Points that met follow the same valley to the same end.
        _, first = np.unique(np.round(q[idx] / merge).astype(np.int64), axis=0, return_index=True)
        dup = np.ones(idx.size, dtype=bool)
        dup[first] = False
        active[idx[dup]] = False
        idx = idx[~dup]
        gn = np.linalg.norm(g[idx], axis=1)
        smooth_min = gn <= 1e-6 * scale  # a smooth stationary point: Newton's business
        if known.shape[0]:
            near = np.linalg.norm(q[idx, None, :] - known[None, :, :], axis=2).min(axis=1)
            smooth_min |= near < ell / 20.0
        active[idx[smooth_min]] = False
        idx, gn = idx[~smooth_min], gn[~smooth_min]
        if idx.size == 0:
            break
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
        if not np.any(mv):
            continue
        j = idx[mv]
        m = j.size
        trial = q[j] - alpha[j, None] * (w[mv] / wn[mv, None])
        ts = field.sample(trial)
        tv, tg, tc = ts.total.value, ts.total.gradient, ts.min_clearance
        ok = (tv < P[j] - 1e-4 * alpha[j] * wn[mv]) & (tc > 0.0)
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
        ended = stuck[eps[stuck] < 1e-9 * ell]
        kink[ended] = True
        active[ended] = False
        gone = tc[ok] >= field.D  # left the repelling regions: going to the goal
        active[acc[gone]] = False
        upd = np.concatenate([acc, stuck])
        if upd.size and m:
            gp[upd], gm[upd] = sides(q[upd], g[upd], eps[upd])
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


def dedupe(pts: Array, tol: float) -> Array:
    if pts.shape[0] == 0:
        return pts
    keys = np.round(pts / max(tol, 1e-300)).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    cand = pts[np.sort(first)]
    out: list[Array] = []
    for p in cand:
        if all(np.linalg.norm(p - o) > 10.0 * tol for o in out):
            out.append(p)
    return np.array(out).reshape(-1, pts.shape[1])
