"""Geometry of the planned goal of the switching controller (Ch. 2, §2.3.1).

In stage B the planned goal ``qp`` slides along the equipotential
``Sr = {q : Pr(q) = Pr(qp(t_AB))}`` in the direction
``n⊥ = ∇Pr⊥(qp)/‖∇Pr⊥(qp)‖`` with ``∇Pr⊥ = ∇Pr × T`` (item 3 of §2.3.1):

- **2-D**: ``T = ±ẑ``.  With ``∇Pr = (gx, gy, 0)`` and ``T = +ẑ``,
  ``∇Pr × T = (gy, −gx)``.  ``∇Pr`` points *into* the obstacle, so ``T = +ẑ``
  makes ``qp`` circle the obstacle counter-clockwise (the obstacle on its left):
  the gain ``direction = "ccw"``; ``"cw"`` is ``T = −ẑ``.
- **3-D**: ``T`` must be a tangent of the level surface at ``qp(t_AB)``.  At a local
  minimum ``−∇Pa ∥ ∇Pr`` so the goal singles out no tangent; we take
  ``T = ±normalize(∇Pr × a)`` with ``a`` the coordinate axis least aligned with
  ``∇Pr(qp(t_AB))`` (ties: the first, x before y before z), ``+`` for
  ``direction = "ccw"`` and ``−`` for ``"cw"``, fixed for that stage B.  Then
  ``∇Pr × T`` is tangent to the level surface *and* normal to ``T``: ``qp``
  travels in the *escape plane* ``Π`` through ``qp(t_AB)`` with normal ``T``, i.e.
  along the plane curve ``Sr ∩ Π`` (the ``Cr`` of Lemma 2.3.2).  For an obstacle
  face normal to z the first move is along ``−x`` for ``"ccw"``.

**Interpretation** (of (2.3.3), whose dots the text lost): integrating ``n⊥``
drifts off the level set, so after every move ``qp`` is projected back onto
``Pr(qp) = level`` by Newton steps along ``∇Pr`` (three by default) (in 3-D along ``∇Pr`` projected onto ``Π``, which
keeps ``qp`` exactly in the escape plane).

Where ``∇Pr(qp)`` vanishes (between two obstacles whose pushes cancel) the last
non-vanishing gradient is used for the direction and the Newton step is skipped,
so ``qp`` coasts through instead of producing NaN.
"""

from __future__ import annotations

import numpy as np

from sandbox.core.compiled import numba_enabled
from sandbox.core.constants import TINY
from sandbox.core.fields.barrier_compiled import log_barrier_sum, newton_rows
from sandbox.core.fields.potentials import repulsive
from sandbox.core.rows import row_dot, row_norm
from sandbox.core.types import Array, BoolArray
from sandbox.core.world import WorldView

__all__ = ["escape_tangent", "perp_direction", "project_to_level", "repulsion_at"]


def _unit(x: Array) -> tuple[Array, BoolArray]:
    """Rows of ``x`` normalised, and a mask of rows that could be (norm > TINY)."""
    n = row_norm(x)
    ok = n > TINY
    out = np.divide(x, n[:, None], out=np.zeros_like(x), where=ok[:, None])
    return out, ok


def repulsion_at(world: WorldView, points: Array, D: float, k2: float) -> tuple[Array, Array]:
    """``Pr`` (2.1.5) and ``∇Pr`` at ``(K, dim)`` points for the robot's radius."""
    f = repulsive(world.clearance(points, cutoff=D), D, k2)
    return f.value, f.gradient


def escape_tangent(grad: Array, sign: float) -> Array:
    """3-D ``T`` of the module doc: ``sign·normalize(∇Pr × a)``, ``(K, 3)``.

    ``a`` is the axis with the smallest ``|∇Pr·e_i|``; it is never parallel to a
    non-zero ``∇Pr``, so the cross product is non-zero.  For a zero gradient
    (no direction to be tangent to) the z axis is returned.
    """
    k = grad.shape[0]
    axis = np.zeros_like(grad)
    axis[np.arange(k), np.argmin(np.abs(grad), axis=1)] = 1.0
    t, ok = _unit(np.cross(grad, axis))
    t[~ok] = (0.0, 0.0, 1.0)
    return sign * t


def perp_direction(grad: Array, sign: float, tangent: Array | None) -> tuple[Array, BoolArray]:
    """``n⊥ = ∇Pr × T / ‖∇Pr × T‖`` and a mask of rows where it is defined.

    2-D (``tangent is None``): ``T = sign·ẑ`` so ``n⊥ = sign·(gy, −gx)/‖g‖``.
    3-D: ``tangent`` is ``(K, 3)``.
    """
    if tangent is None:
        rot = sign * np.stack([grad[:, 1], -grad[:, 0]], axis=1)
        return _unit(rot)
    return _unit(np.cross(grad, tangent))


def project_to_level(
    world: WorldView,
    points: Array,
    level: Array,
    tangent: Array | None,
    *,
    D: float,
    k2: float,
    max_step: float,
    iterations: int = 3,
    tol: float = 1e-7,
) -> tuple[Array, Array, Array]:
    """Newton-project ``points`` onto ``Pr = level`` along ``∇Pr`` (in-plane in 3-D).

    Each iteration moves ``q ← q − (Pr(q) − level)·g/(∇Pr·g)`` with ``g = ∇Pr``
    (3-D: ``g = ∇Pr − (∇Pr·T)T``), the step capped at ``max_step`` metres and
    skipped where the gradient vanishes or ``Pr`` is not finite.  Rows whose error
    is already below ``tol`` metres stop iterating (one evaluation suffices for the
    tiny drift of one time step; corners of the level set take more).

    Returns the projected points, ``∇Pr`` at the *input* points (``(K, dim)``, the
    direction for the next move, see below) and the level-set error in metres,
    ``|Pr − level|/‖∇Pr‖``, at that evaluation: an upper bound on the error after
    it, since Newton converges quadratically from there.  The error is ``inf`` for
    rows whose point is inside an obstacle (``Pr = ∞``).

    Why the gradient at the input points: where the level set has a kink (the
    ridge of the distance function in a concave corner of the free space) a move
    along one face's level line overshoots the kink and the Newton step brings the
    point back exactly onto the kink, whose gradient is still the old face's.  The
    gradient of the overshooting point is the new face's, so the next move follows
    the level set round the corner instead of stalling there.  On smooth parts the
    two gradients differ by the drift of one step.
    """
    if numba_enabled():
        return _project_compiled(
            world, points, level, tangent, D=D, k2=k2, max_step=max_step,
            iterations=iterations, tol=tol,
        )  # fmt: skip
    q = points.copy()
    grad = np.zeros_like(q)
    first = True
    err = np.zeros(q.shape[0])
    rows = np.arange(q.shape[0])
    for _ in range(iterations):
        pr, g_full = repulsion_at(world, q[rows], D, k2)
        if first:
            grad = g_full.copy()
            first = False
        if tangent is None:
            g = g_full
        else:
            t = tangent[rows]
            g = g_full - row_dot(g_full, t)[:, None] * t
        denom = row_dot(g_full, g)
        gnorm = row_norm(g_full)
        finite = np.isfinite(pr)
        ok = finite & (denom > TINY * TINY) & (gnorm > TINY)
        resid = np.subtract(pr, level[rows], out=np.zeros_like(pr), where=ok)
        e = np.divide(np.abs(resid), gnorm, out=np.zeros_like(resid), where=ok)
        err[rows] = np.where(finite, e, np.inf)
        step = np.divide(resid, denom, out=np.zeros_like(resid), where=ok)[:, None] * g
        length = row_norm(step)
        scale = np.minimum(1.0, max_step / np.maximum(length, 1e-300))
        q[rows] = q[rows] - step * scale[:, None]
        rows = rows[ok & (e > tol)]
        if rows.size == 0:
            break
    return q, grad, err


def _project_compiled(
    world: WorldView,
    points: Array,
    level: Array,
    tangent: Array | None,
    *,
    D: float,
    k2: float,
    max_step: float,
    iterations: int,
    tol: float,
) -> tuple[Array, Array, Array]:
    """:func:`project_to_level` through the kernels of :mod:`sandbox.core.fields.barrier_compiled`."""
    q = np.array(points, dtype=np.float64, copy=True)
    n = q.shape[0]
    err = np.zeros(n)
    rows = np.arange(n)
    planar = tangent is not None
    tan = tangent if tangent is not None else np.zeros((n, 3))
    lev = np.ascontiguousarray(level, dtype=np.float64)
    radius = world.radius
    grad = np.zeros_like(q)
    for it in range(iterations):
        dist = world.obstacles.distance(q[rows], cutoff=D + radius)
        pr, g_full = log_barrier_sum(dist.value, dist.normal, radius, D, k2)
        if it == 0:
            grad = g_full
        rows = newton_rows(q, rows, pr, g_full, lev, tan, planar, max_step, tol, err)
        if rows.size == 0:
            break
    return q, grad, err
