"""Compiled steps of the kink-minimum descent (:mod:`sandbox.core.analysis.stationary_kinks`).

Optional like :mod:`sandbox.core.packed_jit` (numba, the ``fast`` extra):
:func:`~sandbox.core.analysis.stationary_kinks.kink_minima` uses them when
:data:`~sandbox.core.packed_jit.AVAILABLE`; its numpy :func:`plan_step` and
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

from sandbox.core.analysis.stationary_kinks import active_firsts, near_known
from sandbox.core.packed_jit import kernel

__all__ = ["accept_step", "plan_step"]

# Up to this many pairs (active seeds squared, or seeds × known points) the seed
# merge and the known-point test run as compiled loops over all pairs.
_SMALL = 1 << 14


@kernel
def _norm(x, i):  # type: ignore[no-untyped-def]
    """``‖x[i]‖`` as ``np.linalg.norm(x, axis=1)[i]``."""
    s = x[i, 0] * x[i, 0]
    for k in range(1, x.shape[1]):
        s += x[i, k] * x[i, k]
    return math.sqrt(s)


def plan_step(q, g, gp, gm, alpha, known, scale, near, merge, active, kink):  # type: ignore[no-untyped-def]
    """:func:`~sandbox.core.analysis.stationary_kinks.plan_step`, compiled.

    The merge of seeds sharing a cell and the test against the ``known`` points are
    the numpy path's own (:func:`~sandbox.core.analysis.stationary_kinks.active_firsts`,
    :func:`~sandbox.core.analysis.stationary_kinks.near_known`), both near-linear;
    the per-seed arithmetic is compiled.
    """
    n = int(np.count_nonzero(active))
    if n * max(n, known.shape[0]) <= _SMALL:  # the quadratic loops compiled are cheapest
        idx, close = _small_prep(q, known, near, merge, active)
    else:
        idx = active_firsts(q, merge, active)
        close = near_known(q[idx], known, near)
    return _plan(q, g, gp, gm, alpha, idx, close, scale, active, kink)


@kernel
def _small_prep(q, known, near, merge, active):  # type: ignore[no-untyped-def]
    """:func:`active_firsts` and :func:`near_known` by direct loops (few seeds)."""
    dim = q.shape[1]
    cand = np.flatnonzero(active)
    n = cand.shape[0]
    cells = np.empty((n, dim))
    for a in range(n):
        for k in range(dim):
            cells[a, k] = np.rint(q[cand[a], k] / merge)
    keep = np.ones(n, dtype=np.bool_)
    for a in range(1, n):
        for b in range(a):
            if keep[b]:
                same = True
                for k in range(dim):
                    if cells[a, k] != cells[b, k]:
                        same = False
                        break
                if same:
                    keep[a] = False
                    active[cand[a]] = False
                    break
    idx = cand[keep]
    close = np.zeros(idx.shape[0], dtype=np.bool_)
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
    return idx, close


@kernel
def _plan(q, g, gp, gm, alpha, idx, close, scale, active, kink):  # type: ignore[no-untyped-def]
    dim = q.shape[1]
    n = idx.shape[0]
    j = np.empty(n, dtype=np.intp)
    trial = np.empty((n, dim))
    wn_out = np.empty(n)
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
    return j[:m], trial[:m], wn_out[:m]


@kernel
def accept_step(q, P, g, alpha, eps, active, kink, j, trial, wn, tv, tg, tc, eps_end, D):  # type: ignore[no-untyped-def]
    """:func:`~sandbox.core.analysis.stationary_kinks.accept_step`, compiled."""
    dim = q.shape[1]
    m = j.shape[0]
    acc = np.empty(m, dtype=np.intp)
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
            acc[na] = i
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
    upd = np.empty(u, dtype=np.intp)
    upd[:na] = acc[:na]
    upd[na:] = stuck[:ns]
    sides = np.empty((2 * u, dim))
    for a in range(u):
        i = upd[a]
        den = max(_norm(g, i), 1e-300)
        for k in range(dim):
            step = eps[i] * (g[i, k] / den)
            sides[a, k] = q[i, k] + step
            sides[u + a, k] = q[i, k] - step
    return upd, sides
