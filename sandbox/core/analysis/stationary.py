"""Stationary points of the composite potential (Definition 4, eq. 2.1.7).

``q*`` is stationary when ``−∇Pa(q*) = ∇Pr(q*)``.  Outside every repelling region
``∇P = ∇Pa = 2k1(q − qg)`` vanishes only at the goal, so every other stationary
point lies where some clearance is in ``(0, D)``.  The search is a multi-start
damped Newton iteration on ``∇P = 0``, vectorised over all seeds at once:

1. **Seeds**: for each obstacle, a regular grid over its bounding box grown by
   ``D + R`` and clipped to the bounds (spacing ``min(D, 2·size, ℓ)/4`` with
   ``size`` the obstacle's largest bounding-box side and ``ℓ = min(D, shortest
   side of the bounds)``, at most ``seeds_per_axis`` points per axis), kept
   where ``0 < d < D`` and the forces face each other (``⟨∇Pa, −∇Pr⟩ > 0``, as
   they do near any ``q*``).  Capping the spacing by the extents matters for
   large ``D``: ``D/4`` alone gave a ``D = 1000`` field on a 20 m scene one seed.  The goal is seeded too (it is the global minimum when it
   lies outside every repelling region and is reported separately).
2. **Newton step** for every active seed at once: batched Hessians ``(N, dim, dim)``
   from :func:`sandbox.core.potentials.repulsive`, decomposed with the batched
   ``np.linalg.eigh``; the step ``Δ = −H⁻¹∇P`` uses the eigenvalues floored in
   magnitude (``|λ| ≥ 1e-9·scale``, sign kept), so singular Hessians never divide
   by zero and saddles stay attractive for the iteration (plain Newton, not
   descent).  Steps are capped at ``ℓ/2``.
3. **Damping**: a backtracking line search on ``‖∇P‖`` (halve until the trial is
   collision-free and ``‖∇P‖`` decreased; 12 halvings at most).
4. Seeds that leave every repelling region (they are heading for the goal), leave
   the bounds, or stop making progress are dropped; converged seeds
   (``‖∇P‖ ≤ gtol``) are de-duplicated (positions within ``1e-6·extent``).

Each point carries the eigenvalues of the Jacobian of ``−∇P`` (that is ``−∇²P``)
sorted descending, and its kind: ``local_minimum`` (all < 0), ``local_maximum``
(all > 0), else ``saddle``.

**Kink minima.**  The clearance of one polygon is a minimum over its edges; on
its medial axis (behind a sharp concave corner) it is not differentiable and
``P = Pa + Pr(d)`` has a V-shaped valley (``Pr`` is decreasing in ``d``, so only
valleys, never ridges).  A local minimum can sit in such a valley, where ``∇P``
jumps instead of vanishing: Newton cannot converge there, and the engine's robots
chatter around it instead of coming to rest.  With ``nonsmooth=True`` (default)
the seeds Newton gave up on are descended by two-sided gradient sampling
(:func:`~sandbox.core.analysis.stationary_kinks.kink_minima`); the minima found are reported with ``smooth = False``
(their ``eigenvalues`` are those of one side and only ``kind`` is meaningful).
They count for ``Pc`` (Definition 10): a robot starting below the level of such
a point can end there.  Rounding the corners (Definition 14, ``rf ≥ D + R``)
removes the kinks.

**Limits.**  A stationary point whose Newton basin is smaller than the seed
spacing can be missed (pass ``spacing`` to refine); so can minima on the boundary
of a repelling region (``d = D``, where ``P`` is only C¹).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary_kinks import dedupe, first_rows, kink_minima, search_length
from sandbox.core.geometry import Shape
from sandbox.core.types import Array

__all__ = [
    "StationaryKind",
    "StationaryPoint",
    "StationarySearch",
    "classify",
    "find_stationary_points",
    "seed_points",
    "seed_spacing",
]

StationaryKind = Literal["local_minimum", "saddle", "local_maximum"]


@dataclass(frozen=True)
class StationaryPoint:
    """One stationary point ``q*`` of ``P`` other than the goal.

    Attributes:
        position: ``(dim,)``.
        kind: ``local_minimum``, ``saddle`` or ``local_maximum``.
        eigenvalues: ``(dim,)`` of the Jacobian of ``−∇P`` (``= −∇²P``), descending.
        eigenvectors: ``(dim, dim)`` columns matching ``eigenvalues``.
        potential: ``P(q*)``.
        hessian: ``(dim, dim)`` ``∇²P(q*)``.
        grad_attractive, grad_repulsive: ``∇Pa(q*)`` and ``∇Pr(q*)`` (opposite).
        hessian_attractive, hessian_repulsive: their Hessians.
        residual: ``‖∇P(q*)‖`` after the iteration.
        clearance: robot clearance to the nearest obstacle.
        active: indices of the obstacles whose repelling region contains ``q*``.
        smooth: ``False`` for a *kink minimum*: ``P`` is not differentiable there
            (see the module doc); ``eigenvalues`` and the Hessians are then those of
            the side of the kink the geometry reports, and only ``kind`` (a local
            minimum, by direct comparison of ``P`` around it) is meaningful.
    """

    position: Array
    kind: StationaryKind
    eigenvalues: Array
    eigenvectors: Array
    potential: float
    hessian: Array
    grad_attractive: Array
    grad_repulsive: Array
    hessian_attractive: Array
    hessian_repulsive: Array
    residual: float
    clearance: float
    active: tuple[int, ...]
    smooth: bool = True


@dataclass(frozen=True)
class StationarySearch:
    """The result of :func:`find_stationary_points`.

    Attributes:
        points: stationary points other than the goal, sorted by potential.
        goal: ``(dim,)`` the goal.
        goal_is_minimum: the goal lies outside every repelling region, so it is
            the global minimum ``P = 0`` (reported here, not in ``points``).
        seeds: number of Newton seeds.
        iterations: Newton iterations until the last seed finished.
        wall_time_s: time of the search.
    """

    points: tuple[StationaryPoint, ...]
    goal: Array
    goal_is_minimum: bool
    seeds: int
    iterations: int
    wall_time_s: float

    def of_kind(self, kind: StationaryKind) -> tuple[StationaryPoint, ...]:
        return tuple(p for p in self.points if p.kind == kind)

    @property
    def local_minima(self) -> tuple[StationaryPoint, ...]:
        return self.of_kind("local_minimum")


def classify(eigenvalues: Array) -> StationaryKind:
    """Kind of a stationary point from the eigenvalues of ``−∇²P``."""
    ev = np.asarray(eigenvalues, dtype=float)
    if np.all(ev < 0.0):
        return "local_minimum"
    if np.all(ev > 0.0):
        return "local_maximum"
    return "saddle"


def seed_spacing(field: PotentialField, shape: Shape) -> float:
    """Seed spacing around one obstacle: ``min(D, 2·size, ℓ)/4``.

    ``size`` is the largest side of the obstacle's bounding box and ``ℓ`` the
    search length (:func:`~sandbox.core.analysis.stationary_kinks.search_length`).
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
    if raw.shape[0]:
        active = (field.distances(raw).value < D).sum(axis=1)
        pts = np.concatenate([pts, raw[active >= 2]])
    s = field.sample(pts)
    d = s.min_clearance
    # At q* the forces balance, ∇Pa = −∇Pr; where they point 90° or more apart
    # from that (⟨∇Pa, −∇Pr⟩ ≤ 0) no stationary point is near.
    facing = np.einsum("ij,ij->i", s.attractive.gradient, -s.repulsive.gradient) > 0.0
    keep = (d > 0.0) & (d < D) & facing
    keep[0] = True  # the goal
    return pts[keep]


#: Line-search step lengths, one field evaluation per group.
_ALPHAS = (np.ones(1), 0.5 ** np.arange(1, 4), 0.5 ** np.arange(4, 10))
_PATIENCE = 4  # iterations without halving ‖∇P‖ before a seed is dropped


def _newton_step(grad: Array, hess: Array, floor: float, cap: float) -> Array:
    w, v = np.linalg.eigh(hess)
    w = np.where(np.abs(w) < floor, np.where(w < 0.0, -floor, floor), w)
    coef = np.einsum("nji,nj->ni", v, grad) / w
    step = -np.einsum("nij,nj->ni", v, coef)
    norm = np.linalg.norm(step, axis=1, keepdims=True)
    return step * np.minimum(1.0, cap / np.maximum(norm, 1e-300))


def find_stationary_points(
    field: PotentialField,
    *,
    seeds: Array | None = None,
    spacing: float | None = None,
    seeds_per_axis: int | None = None,
    max_iter: int = 60,
    gtol: float | None = None,
    nonsmooth: bool = True,
) -> StationarySearch:
    """All stationary points of ``field`` inside its bounds (see the module doc).

    ``gtol`` is the convergence threshold on ``‖∇P‖``; by default
    ``1e-9·(1 + 2k1·extent)`` with ``extent`` the diagonal of the bounds.
    ``nonsmooth``: also look for kink minima from the seeds Newton gave up on.
    """
    start = time.perf_counter()
    lo_b, hi_b = field.bounds
    extent = float(np.linalg.norm(hi_b - lo_b))
    scale = 1.0 + 2.0 * field.k1 * extent
    gtol = 1e-9 * scale if gtol is None else float(gtol)
    floor = 1e-9 * (2.0 * field.k1 + field.k2 / field.D**2)
    ell = search_length(field)
    cap = 0.5 * ell
    margin = ell + field.radius
    goal = np.asarray(field.goal, dtype=float)
    goal_is_minimum = bool(field.clearance(goal[None, :])[0] >= field.D)

    q = (
        seed_points(field, spacing=spacing, seeds_per_axis=seeds_per_axis)
        if seeds is None
        else np.asarray(seeds, dtype=float)
    )
    n_seeds = q.shape[0]
    converged: list[Array] = []
    suspects: list[Array] = []
    it = 0
    merge = 1e-4 * ell
    if n_seeds:
        s = field.sample(q, hessian=True)
        assert s.total.hessian is not None
        g, hess = s.total.gradient, s.total.hessian
        gn = np.linalg.norm(g, axis=1)
        slow = np.zeros(n_seeds, dtype=np.int64)
        for it in range(1, max_iter + 1):  # noqa: B007
            done = gn <= gtol
            if np.any(done):
                converged.append(q[done])
            # Seeds that met another one follow the same path from now on.
            keep = np.zeros(q.shape[0], dtype=bool)
            keep[first_rows(np.round(q / merge).astype(np.int64))] = True
            keep &= ~done
            q, g, gn, hess, slow = q[keep], g[keep], gn[keep], hess[keep], slow[keep]
            if q.shape[0] == 0:
                break
            step = _newton_step(g, hess, floor, cap)
            accepted = np.zeros(q.shape[0], dtype=bool)
            new_q, new_g, new_gn = q.copy(), g.copy(), gn.copy()
            new_h = hess.copy()  # rows without a step keep theirs
            new_d = np.zeros(q.shape[0])
            todo = np.arange(q.shape[0])
            # Backtracking, several step lengths per field evaluation (the per-call
            # overhead of the distance kernels dominates at these sizes).
            for alphas in _ALPHAS:
                m = alphas.size
                trial = (q[todo, None, :] + alphas[None, :, None] * step[todo, None, :]).reshape(
                    -1, q.shape[1]
                )
                _, t_grad, t_clear = field.values(trial)
                tgn = np.linalg.norm(t_grad, axis=1).reshape(-1, m)
                td = t_clear.reshape(-1, m)
                good = (td > 0.0) & (tgn < gn[todo, None]) & np.isfinite(tgn)
                ok = good.any(axis=1)
                pick = np.argmax(good, axis=1)  # the longest acceptable step
                flat = np.arange(todo.size) * m + pick
                idx = todo[ok]
                sel = flat[ok]
                new_q[idx], new_g[idx] = trial[sel], t_grad[sel]
                new_gn[idx], new_d[idx] = tgn.ravel()[sel], td.ravel()[sel]
                accepted[idx] = True
                todo = todo[~ok]
                if todo.size == 0:
                    break
            # Hessians only where a step was taken (the trials need ‖∇P‖ alone).
            took = np.flatnonzero(accepted)
            if took.size:
                hs = field.sample(new_q[took], hessian=True).total.hessian
                assert hs is not None
                new_h[took] = hs
            # A seed that cannot improve but is within 1000·gtol is at round-off level.
            stalled = ~accepted & (gn <= 1e3 * gtol)
            if np.any(stalled):
                converged.append(q[stalled])
            slow = np.where(accepted & (new_gn > 0.5 * gn), slow + 1, 0)
            inside = np.all((new_q >= lo_b - margin) & (new_q <= hi_b + margin), axis=1)
            # Outside every repelling region ∇P = ∇Pa: that seed is going to the goal.
            # Seeds that crawl (no halving of ‖∇P‖ in _PATIENCE steps) sit on a kink.
            keep = accepted & inside & (new_d < field.D) & (slow < _PATIENCE)
            lost = (~accepted & ~stalled) | (accepted & inside & (new_d < field.D) & ~keep)
            if np.any(lost):
                suspects.append(np.where(accepted[lost, None], new_q[lost], q[lost]))
            q, g, gn, hess, slow = new_q[keep], new_g[keep], new_gn[keep], new_h[keep], slow[keep]
            if q.shape[0] == 0:
                break
        done = gn <= gtol
        if np.any(done):
            converged.append(q[done])
    pts = dedupe(
        np.concatenate(converged) if converged else np.zeros((0, field.dim)), 1e-6 * extent
    )
    pts = pts[np.linalg.norm(pts - goal, axis=1) > 1e-6 * extent] if goal_is_minimum else pts
    pts = pts[np.all((pts >= lo_b) & (pts <= hi_b), axis=1)]
    points = _describe(field, pts)
    if nonsmooth and suspects:
        known = np.array([p.position for p in points]).reshape(-1, field.dim)
        kinks = kink_minima(field, np.concatenate(suspects), scale, known)
        kinks = kinks[np.all((kinks >= lo_b) & (kinks <= hi_b), axis=1)]
        points = tuple(
            sorted(points + _describe(field, kinks, smooth=False), key=lambda p: p.potential)
        )
    return StationarySearch(
        points=points,
        goal=goal,
        goal_is_minimum=goal_is_minimum,
        seeds=int(n_seeds),
        iterations=int(it),
        wall_time_s=time.perf_counter() - start,
    )


def _describe(
    field: PotentialField, pts: Array, *, smooth: bool = True
) -> tuple[StationaryPoint, ...]:
    if pts.shape[0] == 0:
        return ()
    s = field.sample(pts, hessian=True)
    assert s.total.hessian is not None and s.attractive.hessian is not None
    assert s.repulsive.hessian is not None
    jac = -s.total.hessian
    w, v = np.linalg.eigh(jac)
    order = np.argsort(-w, axis=1)
    w = np.take_along_axis(w, order, axis=1)
    v = np.take_along_axis(v, order[:, None, :], axis=2)
    out = []
    for i in range(pts.shape[0]):
        out.append(
            StationaryPoint(
                position=pts[i].copy(),
                kind=classify(w[i]) if smooth else "local_minimum",
                eigenvalues=w[i].copy(),
                eigenvectors=v[i].copy(),
                potential=float(s.total.value[i]),
                hessian=s.total.hessian[i].copy(),
                grad_attractive=s.attractive.gradient[i].copy(),
                grad_repulsive=s.repulsive.gradient[i].copy(),
                hessian_attractive=s.attractive.hessian[i].copy(),
                hessian_repulsive=s.repulsive.hessian[i].copy(),
                residual=float(np.linalg.norm(s.total.gradient[i])),
                clearance=float(s.min_clearance[i]),
                active=tuple(int(k) for k in np.flatnonzero(s.clearance[i] < field.D)),
                smooth=smooth,
            )
        )
    out.sort(key=lambda p: p.potential)
    return tuple(out)
