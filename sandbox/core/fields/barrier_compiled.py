"""Compiled kernels of the log barrier (2.1.5) and its level-set projection.

Optional (numba, the ``fast`` extra): callers use them only when
:func:`sandbox.core.compiled.numba_enabled`, and the numpy code they replace stays the
reference in the tests.

- :func:`log_barrier_sum`: ``Pr = Σi Pri`` and ``∇Pr = Σi Pri'(di)∇di`` from the
  clearances ``(N, M)`` and their normals, as :func:`sandbox.core.fields.potentials.repulsive`
  computes them, to the last bit (numpy's logarithms, the sum over obstacles in
  numpy's pairwise order).
- :func:`field_values`: ``P = Pa + Pr`` (2.1.7), ``∇P`` and the smallest clearance
  of each point in one kernel, as :meth:`~sandbox.core.analysis.field.PotentialField.sample`
  computes them through :func:`~sandbox.core.fields.potentials.attractive`, the barrier sum
  and :func:`~sandbox.core.fields.potentials.composite` (the many small batches of the
  kink-minimum descent pay for every numpy call).
- :func:`barrier_derivatives`: ``Pri'(di)`` and ``Pri''(di)`` of every pair, as
  :func:`~sandbox.core.fields.profiles.log_barrier_profile` computes them (the Hessians of
  the stationary-point search need no logarithm).
- :func:`newton_rows`: one Newton step of
  :func:`sandbox.core.controllers.switching.plan.project_to_level` for the rows
  still iterating.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.compiled import kernel, numba_enabled
from sandbox.core.constants import BARRIER_FLOOR, TINY
from sandbox.core.fields.profiles import log_barrier_profile
from sandbox.core.types import Array

__all__ = ["barrier_derivatives", "field_values", "log_barrier_sum", "newton_rows"]

_FLOOR = BARRIER_FLOOR
_TINY = TINY


@kernel
def _pairwise(a):  # type: ignore[no-untyped-def]
    """``np.add.reduce`` of a short contiguous row, in numpy's order (≤ 128 terms)."""
    n = a.shape[0]
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[0], a[1], a[2], a[3]
    r4, r5, r6, r7 = a[4], a[5], a[6], a[7]
    i = 8
    while i < n - (n % 8):
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i]
        i += 1
    return res


def log_barrier_sum(
    value: Array, normal: Array, shift: float, D: float, kr: float
) -> tuple[Array, Array]:
    """``(Pr (N,), ∇Pr (N, dim))`` of (2.1.5) for clearances ``value − shift``.

    The logarithms are numpy's (its vectorised ``log`` and libm's may differ in the
    last bit); the rest is one kernel.
    """
    d = value - shift if shift else value
    logs = np.log(D / np.maximum(d, _FLOOR * D))
    # Outputs allocated here: an array a kernel creates costs more to hand back.
    total, grad = np.empty(value.shape[0]), np.zeros((value.shape[0], normal.shape[2]))
    _barrier_into(value, normal, shift, D, kr, logs, total, grad)
    return total, grad


@kernel
def _barrier_into(value, normal, shift, D, kr, logs, total, grad):  # type: ignore[no-untyped-def]
    n, m = value.shape
    dim = normal.shape[2]
    terms = np.empty(m)
    floor = _FLOOR * D
    for i in range(n):
        for j in range(m):
            d = value[i, j] - shift
            if d < D:
                dd = d if d > floor else floor
                terms[j] = kr * (logs[i, j] - (D - dd) / D)
                d1 = kr * (1.0 / D - 1.0 / dd)
                for k in range(dim):
                    grad[i, k] += d1 * normal[i, j, k]
            else:
                terms[j] = 0.0
            if d <= 0.0:
                terms[j] = np.inf
        total[i] = _pairwise(terms) if m <= 128 else np.sum(terms)


def field_values(
    q: Array,
    goal: Array,
    k1: float,
    value: Array,
    normal: Array,
    D: float,
    kr: float,
    ratio: Array | None = None,
) -> tuple[Array, Array, Array]:
    """``(P (N,), ∇P (N, dim), min clearance (N,))`` from the clearances ``value (N, M)``.

    The logarithms are numpy's (as :func:`log_barrier_sum`), computed in one buffer:
    ``ratio``, ``D/max(d, 1e-9·D)`` if the caller has it (it is then overwritten);
    the outputs are allocated here and filled by one kernel (an array a kernel
    creates costs more to hand back: the many small batches of the kink descent).
    """
    if ratio is None:
        ratio = np.maximum(value, _FLOOR * D)
        np.divide(D, ratio, out=ratio)
    logs = np.log(ratio, out=ratio)
    n, dim = q.shape
    total, grad, dmin = np.empty(n), np.zeros((n, dim)), np.empty(n)
    _field_values_into(q, goal, k1, value, normal, D, kr, logs, total, grad, dmin)
    return total, grad, dmin


@kernel
def _field_values_into(q, goal, k1, value, normal, D, kr, logs, pr, grad, dmin):  # type: ignore[no-untyped-def]
    _barrier_into(value, normal, 0.0, D, kr, logs, pr, grad)
    n, dim = q.shape
    m = value.shape[1]
    dk = 2.0 * k1
    for i in range(n):
        s = 0.0
        for k in range(dim):
            e = q[i, k] - goal[k]
            s = s + e * e if k else e * e
            grad[i, k] = dk * e + grad[i, k]
        pr[i] = k1 * s + pr[i]
        c = np.inf
        if m:
            c = value[i, 0]
            for j in range(1, m):
                c = min(c, value[i, j])
        dmin[i] = c


def barrier_derivatives(value: Array, D: float, kr: float) -> tuple[Array, Array]:
    """``(dPr/dd, d²Pr/dd²)`` ``(N, M)`` of (2.1.5) at the clearances ``value``.

    ``kr(1/D − 1/d)`` and ``kr/d²`` below ``D`` (``d`` floored at ``1e-9·D``), 0 beyond:
    :func:`~sandbox.core.fields.profiles.log_barrier_profile`'s operations, one element at
    a time, so the same bits; that function itself without numba.
    """
    if not numba_enabled():
        _, d1, d2 = log_barrier_profile(value, D, kr)
        assert d2 is not None
        return d1, d2
    d1, d2 = np.empty_like(value), np.empty_like(value)
    _derivatives_into(value, D, kr, d1, d2)
    return d1, d2


@kernel
def _derivatives_into(value, D, kr, d1, d2):  # type: ignore[no-untyped-def]
    n, m = value.shape
    floor = _FLOOR * D
    inv_d = 1.0 / D
    for i in range(n):
        for j in range(m):
            d = value[i, j]
            if d < D:
                # np.maximum(d, floor): NaN stays NaN (d < D is then False anyway)
                dd = d if d >= floor else floor
                d1[i, j] = kr * (inv_d - 1.0 / dd)
                d2[i, j] = kr / (dd * dd)
            else:
                d1[i, j] = 0.0
                d2[i, j] = 0.0


@kernel
def newton_rows(q, rows, pr, g_full, level, tangent, planar, max_step, tol, err):  # type: ignore[no-untyped-def]
    """Move ``q[rows]`` one Newton step towards ``Pr = level``; the rows to go on with.

    ``pr``/``g_full`` are ``Pr``/``∇Pr`` at ``q[rows]``; ``tangent`` ``(N, 3)`` is used
    when ``planar`` (3-D: the step stays normal to ``T``).  ``err`` ``(N,)`` gets the
    level-set error in metres (``inf`` inside an obstacle).
    """
    dim = q.shape[1]
    keep = np.zeros(rows.shape[0], dtype=np.bool_)
    g = np.empty(dim)
    for a in range(rows.shape[0]):
        r = rows[a]
        if planar:
            s = 0.0
            for k in range(dim):
                s += g_full[a, k] * tangent[r, k]
            for k in range(dim):
                g[k] = g_full[a, k] - s * tangent[r, k]
        else:
            for k in range(dim):
                g[k] = g_full[a, k]
        denom = 0.0
        gn2 = 0.0
        for k in range(dim):
            denom += g_full[a, k] * g[k]
            gn2 += g_full[a, k] * g_full[a, k]
        gnorm = math.sqrt(gn2)
        finite = math.isfinite(pr[a])
        ok = finite and denom > _TINY * _TINY and gnorm > _TINY
        resid = pr[a] - level[r] if ok else 0.0
        e = abs(resid) / gnorm if ok else 0.0
        err[r] = e if finite else np.inf
        c = resid / denom if ok else 0.0
        length2 = 0.0
        for k in range(dim):
            length2 += (c * g[k]) * (c * g[k])
        length = math.sqrt(length2)
        scale = min(1.0, max_step / max(length, 1e-300))
        for k in range(dim):
            q[r, k] = q[r, k] - (c * g[k]) * scale
        keep[a] = ok and e > tol
    return rows[keep]
