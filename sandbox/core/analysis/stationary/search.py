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
   from :func:`sandbox.core.fields.potentials.repulsive`, decomposed with the batched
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
(:func:`~sandbox.core.analysis.stationary.kinks.kink_minima`); the minima found are reported with ``smooth = False``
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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary.kinks import dedupe, first_cells, kink_minima, search_length
from sandbox.core.analysis.stationary.newton import hessians, newton_step
from sandbox.core.analysis.stationary.seeds import seed_points, seed_spacing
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


#: Line-search step lengths, one field evaluation per group.
_ALPHAS = (np.ones(1), 0.5 ** np.arange(1, 4), 0.5 ** np.arange(4, 10))
_PATIENCE = 4  # iterations without halving ‖∇P‖ before a seed is dropped


def find_stationary_points(
    field: PotentialField,
    *,
    seeds: Array | None = None,
    spacing: float | None = None,
    seeds_per_axis: int | None = None,
    max_iter: int = 60,
    gtol: float | None = None,
    nonsmooth: bool = True,
    progress: Callable[[float], None] | None = None,
) -> StationarySearch:
    """All stationary points of ``field`` inside its bounds (see the module doc).

    ``gtol`` is the convergence threshold on ``‖∇P‖``; by default
    ``1e-9·(1 + 2k1·extent)`` with ``extent`` the diagonal of the bounds.
    ``nonsmooth``: also look for kink minima from the seeds Newton gave up on.
    ``progress`` is called with the fraction done (0.1 once seeded, up to 0.7 as
    Newton finishes seeds, up to 1.0 as the kink descent stops them).  Every evaluation runs in the field's
    :meth:`~PotentialField.parts`, so memory stays bounded whatever the number of
    seeds and obstacles.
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
    if progress is not None:
        progress(0.1)
    converged: list[Array] = []
    suspects: list[Array] = []
    it = 0
    merge = 1e-4 * ell
    if n_seeds:
        g = field.values(q)[1]  # sample()'s gradient, to the last bit
        gn = np.linalg.norm(g, axis=1)
        slow = np.zeros(n_seeds, dtype=np.int64)
        for it in range(1, max_iter + 1):  # noqa: B007
            done = gn <= gtol
            if np.any(done):
                converged.append(q[done])
            # Seeds that met another one follow the same path from now on.
            keep = np.zeros(q.shape[0], dtype=bool)
            keep[first_cells(q, merge)] = True
            keep &= ~done
            q, g, gn, slow = q[keep], g[keep], gn[keep], slow[keep]
            if q.shape[0] == 0:
                break
            # Hessians of the seeds that step only (the trials need ‖∇P‖ alone).
            step = newton_step(g, hessians(field, q), floor, cap)
            accepted = np.zeros(q.shape[0], dtype=bool)
            new_q, new_g, new_gn = q.copy(), g.copy(), gn.copy()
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
            if progress is not None:  # the share of seeds done; the kink search last
                progress(0.1 + 0.6 * (1.0 - q.shape[0] / n_seeds))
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
            q, g, gn, slow = new_q[keep], new_g[keep], new_gn[keep], slow[keep]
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
        report = None if progress is None else (lambda f: progress(0.7 + 0.3 * f))
        kinks = kink_minima(field, np.concatenate(suspects), scale, known, progress=report)
        kinks = kinks[np.all((kinks >= lo_b) & (kinks <= hi_b), axis=1)]
        points = tuple(
            sorted(points + _describe(field, kinks, smooth=False), key=lambda p: p.potential)
        )
    if progress is not None:
        progress(1.0)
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
    out: list[StationaryPoint] = []
    for rows, sub, cols in field.parts(pts):
        out.extend(_describe_block(sub, pts[rows], smooth, cols))
    out.sort(key=lambda p: p.potential)
    return tuple(out)


def _describe_block(
    field: PotentialField, pts: Array, smooth: bool, cols: npt.NDArray[np.intp] | None
) -> list[StationaryPoint]:
    """:class:`StationaryPoint` of ``pts`` (``cols``: the obstacles' indices in the full field)."""
    s = field.sample(pts, hessian=True)
    assert s.total.hessian is not None and s.attractive.hessian is not None
    assert s.repulsive.hessian is not None
    jac = -s.total.hessian
    w, v = np.linalg.eigh(jac)
    order = np.argsort(-w, axis=1)
    w = np.take_along_axis(w, order, axis=1)
    v = np.take_along_axis(v, order[:, None, :], axis=2)
    # Per-point fields from whole-array operations first (the same numbers).
    kinds: list[StationaryKind] = ["local_minimum"] * pts.shape[0]
    if smooth:
        neg, pos = np.all(w < 0.0, axis=1).tolist(), np.all(w > 0.0, axis=1).tolist()
        kinds = [
            "local_minimum" if a else "local_maximum" if b else "saddle"
            for a, b in zip(neg, pos, strict=True)
        ]
    clearance = s.min_clearance.tolist()
    value = s.total.value.tolist()
    rows, obstacles = np.nonzero(s.clearance < field.D)
    if cols is not None:
        obstacles = cols[obstacles]
    active: list[list[int]] = [[] for _ in range(pts.shape[0])]
    for r, k in zip(rows.tolist(), obstacles.tolist(), strict=True):
        active[r].append(k)
    out = []
    for i in range(pts.shape[0]):
        out.append(
            StationaryPoint(
                position=pts[i].copy(),
                kind=kinds[i],
                eigenvalues=w[i].copy(),
                eigenvectors=v[i].copy(),
                potential=value[i],
                hessian=s.total.hessian[i].copy(),
                grad_attractive=s.attractive.gradient[i].copy(),
                grad_repulsive=s.repulsive.gradient[i].copy(),
                hessian_attractive=s.attractive.hessian[i].copy(),
                hessian_repulsive=s.repulsive.hessian[i].copy(),
                residual=float(np.linalg.norm(s.total.gradient[i])),
                clearance=clearance[i],
                active=tuple(active[i]),
                smooth=smooth,
            )
        )
    return out
