"""The double integrator's step and usage as compiled loops (:mod:`sandbox.core.robots.models`).

The numpy functions in :mod:`sandbox.core.robots.models` and :mod:`sandbox.core.robots.limits`
stay the reference and the fallback; these perform the same floating-point
operations in the same order (a row norm is ``√(x₀² + x₁² [+ x₂²])`` summed left to
right, as ``np.add.reduce`` does for rows this short), so both give the same bits.
A bound that is ``None`` is passed as ``-1``.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.compiled import kernel
from sandbox.core.constants import DIVISION_FLOOR

__all__ = ["bound", "di_step", "point_flags"]

_FLOOR = DIVISION_FLOOR
_REL = 1e-6  # sandbox.core.robots.limits._REL


@kernel
def _clip_rows(x, bound, out):  # type: ignore[no-untyped-def]
    n, dim = x.shape
    for i in range(n):
        if bound < 0.0:
            for d in range(dim):
                out[i, d] = x[i, d]
            continue
        s = 0.0
        for d in range(dim):
            s += x[i, d] * x[i, d]
        scale = min(1.0, bound / max(math.sqrt(s), _FLOOR))
        for d in range(dim):
            out[i, d] = x[i, d] * scale


@kernel
def di_step(x, u, dt, max_accel, max_speed):  # type: ignore[no-untyped-def]
    """``(x_next, applied)`` of ``_di_step``: ``u`` clipped to ``ā``, ``v + u·dt`` to
    ``v̄``, ``q + ½(v + v')·dt``."""
    n, dim = u.shape
    applied = np.empty((n, dim))
    _clip_rows(u, max_accel, applied)
    w = np.empty((n, dim))
    for i in range(n):
        for d in range(dim):
            w[i, d] = x[i, dim + d] + applied[i, d] * dt
    v_new = np.empty((n, dim))
    _clip_rows(w, max_speed, v_new)
    out = np.empty((n, 2 * dim))
    for i in range(n):
        for d in range(dim):
            out[i, d] = x[i, d] + 0.5 * (x[i, dim + d] + v_new[i, d]) * dt
            out[i, dim + d] = v_new[i, d]
    return out, applied


@kernel
def point_flags(x_next, applied, max_speed, max_accel, n_limits):  # type: ignore[no-untyped-def]
    """``(turn_rate, wheel_speed, active)`` of ``point_usage``: NaN, NaN, and the
    speed and acceleration flags (the value at its bound to a relative 1e-6)."""
    n, dim = applied.shape
    nan = np.full(n, np.nan)
    wheel = np.full(n, np.nan)
    flags = np.zeros((n, n_limits), dtype=np.bool_)
    for i in range(n):
        s = 0.0
        a = 0.0
        for d in range(dim):
            s += x_next[i, dim + d] * x_next[i, dim + d]
            a += applied[i, d] * applied[i, d]
        if max_speed >= 0.0:
            flags[i, 0] = math.sqrt(s) >= max_speed * (1.0 - _REL)
        if max_accel >= 0.0:
            flags[i, 1] = math.sqrt(a) >= max_accel * (1.0 - _REL)
    return nan, wheel, flags


def bound(value: float | None) -> float:
    """A bound for the kernels: ``None`` is ``-1``."""
    return -1.0 if value is None else float(value)
