"""Compiled steps of the kink-minimum descent (:mod:`sandbox.core.analysis.stationary.kinks`).

Optional (numba, the ``fast`` extra):
:func:`~sandbox.core.analysis.stationary.kinks.kink_minima` uses them when
:func:`sandbox.core.compiled.numba_enabled`; its numpy :func:`plan_step` and
:func:`accept_step` stay the reference in the tests.  Each loop performs the numpy
code's floating-point operations in the same order (row sums left to right, as
``np.add.reduce`` over a row of two or three; ``a − b·c`` as numpy evaluates it),
so both paths descend to the same points to the last bit.  The field is evaluated
between the steps by :meth:`~sandbox.core.analysis.field.PotentialField.sample`, on
both paths.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.analysis.stationary.cells import near_known
from sandbox.core.compiled import kernel

__all__ = ["accept_step", "first_cells", "plan_step"]

# Up to this many seed-known pairs the known-point test runs as a compiled loop over
# all pairs (beyond, the numpy path's cell hash).
_SMALL = 1 << 18


@kernel
def _norm(x, i):  # type: ignore[no-untyped-def]
    """``‖x[i]‖`` as ``np.linalg.norm(x, axis=1)[i]``."""
    s = x[i, 0] * x[i, 0]
    for k in range(1, x.shape[1]):
        s += x[i, k] * x[i, k]
    return math.sqrt(s)


def plan_step(q, g, gp, gm, alpha, known, scale, near, merge, active, kink):  # type: ignore[no-untyped-def]
    """:func:`~sandbox.core.analysis.stationary.kinks.plan_step`, compiled.

    The merge of seeds sharing a cell is compiled (two stable sorts, as the numpy
    path's :func:`~sandbox.core.analysis.stationary.kinks.active_firsts`); so is the
    test against the ``known`` points up to ``_SMALL`` pairs, beyond which it is the
    numpy path's :func:`~sandbox.core.analysis.stationary.cells.near_known`.  Both
    give the same index sets as the numpy path.  The outputs are allocated here (an
    array a kernel creates costs more to hand back).
    """
    n = q.shape[0]
    idx = np.empty(n, dtype=np.intp)
    close = np.zeros(n, dtype=np.bool_)
    j = np.empty(n, dtype=np.intp)
    trial = np.empty((n, q.shape[1]))
    wn = np.empty(n)
    if n * known.shape[0] <= _SMALL:  # the usual case: one kernel call
        k = _plan_small(
            q, g, gp, gm, alpha, known, scale, near, merge, active, kink, idx, close, j, trial, wn
        )  # fmt: skip
        return j[:k], trial[:k], wn[:k]
    m = _firsts(q, merge, active, idx)
    idx = idx[:m]
    if m * known.shape[0] <= _SMALL:
        _near_loop(q, idx, known, near, close)
    else:
        close[:m] = near_known(q[idx], known, near)
    k = _plan(q, g, gp, gm, alpha, idx, close, scale, active, kink, j, trial, wn)
    return j[:k], trial[:k], wn[:k]


@kernel
def _plan_small(
    q, g, gp, gm, alpha, known, scale, near, merge, active, kink, idx, close, j, trial, wn
):  # type: ignore[no-untyped-def]
    """``plan_step`` in one call when the known-point test is a loop (``_SMALL``)."""
    m = _firsts(q, merge, active, idx)
    _near_loop(q, idx[:m], known, near, close)
    return _plan(q, g, gp, gm, alpha, idx[:m], close, scale, active, kink, j, trial, wn)


def first_cells(q, size):  # type: ignore[no-untyped-def]
    """``first_rows(np.round(q / size).astype(np.int64))``, compiled (the same indices)."""
    idx = np.empty(q.shape[0], dtype=np.intp)
    m = _firsts(q, size, np.ones(q.shape[0], dtype=np.bool_), idx)
    return idx[:m]


@kernel
def _firsts(q, merge, active, idx):  # type: ignore[no-untyped-def]
    """:func:`active_firsts` into ``idx``; returns how many.

    The cells ``rint(q/merge)`` of the active seeds are ordered by two stable sorts
    (last axis first); in each run of equal cells the first is the lowest index,
    the one kept.  Equal float cells are equal integer cells (|cell| < 2⁶³).
    """
    dim = q.shape[1]
    cand = np.flatnonzero(active)
    n = cand.shape[0]
    cells = np.empty((dim, n))
    for a in range(n):
        for k in range(dim):
            cells[k, a] = np.rint(q[cand[a], k] / merge)
    order = np.arange(n)
    for k in range(dim - 1, -1, -1):
        order = order[np.argsort(cells[k][order], kind="mergesort")]
    first = np.zeros(n, dtype=np.bool_)
    start = 0
    for s in range(1, n + 1):
        same = s < n
        if same:
            for k in range(dim):
                if cells[k, order[s]] != cells[k, order[s - 1]]:
                    same = False
                    break
        if not same:
            first[order[start]] = True
            start = s
    m = 0
    for a in range(n):
        if first[a]:
            idx[m] = cand[a]
            m += 1
        else:
            active[cand[a]] = False
    return m


@kernel
def _near_loop(q, idx, known, near, close):  # type: ignore[no-untyped-def]
    """:func:`near_known` of ``q[idx]`` by a loop over all pairs, into ``close``."""
    dim = q.shape[1]
    for a in range(idx.shape[0]):
        i = idx[a]
        for c in range(known.shape[0]):
            s = 0.0
            for k in range(dim):
                e = known[c, k] - q[i, k]
                s += e * e
            if math.sqrt(s) < near:
                close[a] = True
                break


@kernel
def _plan(q, g, gp, gm, alpha, idx, close, scale, active, kink, j, trial, wn_out):  # type: ignore[no-untyped-def]
    """The per-seed arithmetic of ``plan_step`` into ``j``, ``trial``, ``wn_out``; how many."""
    dim = q.shape[1]
    n = idx.shape[0]
    diff = np.empty(dim)
    w = np.empty(dim)
    smooth_tol = 1e-6 * scale
    m = 0
    for a in range(n):
        i = idx[a]
        gn = _norm(g, i)
        if gn <= smooth_tol or close[a]:
            active[i] = False
            continue
        for k in range(dim):
            diff[k] = gm[i, k] - gp[i, k]
        dd = diff[0] * diff[0]
        num = gp[i, 0] * diff[0]
        for k in range(1, dim):
            dd += diff[k] * diff[k]
            num += gp[i, k] * diff[k]
        t = -num / max(dd, 1e-300)
        t = min(max(t, 0.0), 1.0)
        for k in range(dim):
            w[k] = gp[i, k] + t * diff[k]
        s = w[0] * w[0]
        for k in range(1, dim):
            s += w[k] * w[k]
        wn = math.sqrt(s)
        if wn <= 1e-7 * gn:
            kink[i] = True
            active[i] = False
            continue
        j[m] = i
        for k in range(dim):
            trial[m, k] = q[i, k] - alpha[i] * (w[k] / wn)
        wn_out[m] = wn
        m += 1
    return m


def accept_step(q, P, g, alpha, eps, active, kink, j, trial, wn, tv, tg, tc, eps_end, D):  # type: ignore[no-untyped-def]
    """:func:`~sandbox.core.analysis.stationary.kinks.accept_step`, compiled (outputs
    allocated here)."""
    m = j.shape[0]
    upd = np.empty(m, dtype=np.intp)
    sides = np.empty((2 * m, q.shape[1]))
    u = _accept(q, P, g, alpha, eps, active, kink, j, trial, wn, tv, tg, tc, eps_end, D, upd, sides)
    return upd[:u], sides[: 2 * u]


@kernel
def _accept(q, P, g, alpha, eps, active, kink, j, trial, wn, tv, tg, tc, eps_end, D, upd, sides):  # type: ignore[no-untyped-def]
    dim = q.shape[1]
    m = j.shape[0]
    stuck = np.empty(m, dtype=np.intp)
    na = 0
    ns = 0
    for a in range(m):
        i = j[a]
        if tv[a] < P[i] - 1e-4 * alpha[i] * wn[a] and tc[a] > 0.0:
            for k in range(dim):
                q[i, k] = trial[a, k]
                g[i, k] = tg[a, k]
            P[i] = tv[a]
            alpha[i] *= 1.5
            if tc[a] >= D:
                active[i] = False
            upd[na] = i
            na += 1
        else:
            alpha[i] *= 0.5
            if alpha[i] < 1e-2 * eps[i]:
                eps[i] *= 0.5
                alpha[i] = eps[i]
                if eps[i] < eps_end:
                    kink[i] = True
                    active[i] = False
                stuck[ns] = i
                ns += 1
    u = na + ns
    upd[na:u] = stuck[:ns]
    for a in range(u):
        i = upd[a]
        den = max(_norm(g, i), 1e-300)
        for k in range(dim):
            step = eps[i] * (g[i, k] / den)
            sides[a, k] = q[i, k] + step
            sides[u + a, k] = q[i, k] - step
    return u
