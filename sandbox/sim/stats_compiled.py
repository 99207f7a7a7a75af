"""One compiled pass for a step's bookkeeping (:meth:`RunStats.after_step` and
:meth:`RunStats.after_usage`), used when numba is present.

The numpy methods stay the reference and the fallback; this loop performs their
floating-point operations in the same order (row norms summed left to right as
``np.add.reduce`` does for rows this short; ``np.maximum`` propagates NaN,
``np.fmax`` ignores it), so both give the same bits.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.compiled import kernel

__all__ = ["account", "arrive", "clearances", "record_clearance"]


@kernel
def _maximum(a, b):  # type: ignore[no-untyped-def]
    if a != a or b != b:
        return np.nan
    return a if a >= b else b


@kernel
def _fmax(a, b):  # type: ignore[no-untyped-def]
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b


@kernel
def account(  # type: ignore[no-untyped-def]
    idx, q0, q1, v1, applied, frozen, trapped, turn, wheel, active,
    path_length, max_speed, max_accel, trapped_events, max_turn_rate, max_wheel_speed,
    limit_steps,
):  # fmt: skip
    """Path length, peak speed, acceleration, turn rate and wheel speed, traps and
    steps at a limit of the batch ``idx`` (``trapped`` empty: none reported)."""
    n, dim = q1.shape
    has_traps = trapped.shape[0] == n
    for k in range(n):
        r = idx[k]
        s = 0.0
        sv = 0.0
        for d in range(dim):
            dq = q1[k, d] - q0[k, d]
            s += dq * dq
            sv += v1[k, d] * v1[k, d]
        path_length[r] += math.sqrt(s)
        max_speed[r] = _maximum(max_speed[r], math.sqrt(sv))
        if frozen[k]:
            a = 0.0
        else:
            sa = 0.0
            for d in range(applied.shape[1]):
                sa += applied[k, d] * applied[k, d]
            a = math.sqrt(sa)
            if has_traps and trapped[k]:
                trapped_events[r] += 1
        max_accel[r] = _maximum(max_accel[r], a)
        max_turn_rate[r] = _fmax(max_turn_rate[r], turn[k])
        max_wheel_speed[r] = _fmax(max_wheel_speed[r], wheel[k])
        for j in range(active.shape[1]):
            if active[k, j]:
                limit_steps[r, j] += 1


@kernel
def arrive(  # type: ignore[no-untyped-def]
    pos, vel, goal, tol, static_target, collided, dwell, time_to_goal, inside_since, armed, t
):
    """:meth:`RunStats.reach` at ``t`` for the robots within ``tol`` of ``goal``, and
    the robots at rest there (static target, slower than ``tol``, not collided)."""
    n, dim = pos.shape
    resting = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        s = 0.0
        sv = 0.0
        for d in range(dim):
            e = pos[i, d] - goal[i, d]
            s += e * e
            sv += vel[i, d] * vel[i, d]
        within = math.sqrt(s) <= tol
        if dwell[i] <= 0.0:
            if within and time_to_goal[i] != time_to_goal[i]:
                time_to_goal[i] = t
        elif not within:
            inside_since[i] = np.nan
            armed[i] = True
        else:
            if armed[i] and inside_since[i] != inside_since[i]:
                inside_since[i] = t
            if time_to_goal[i] != time_to_goal[i] and t - inside_since[i] >= dwell[i] - 1e-9:
                time_to_goal[i] = inside_since[i]
        resting[i] = within and math.sqrt(sv) <= tol and static_target[i] and not collided[i]
    return resting


@kernel
def clearances(value, radius, nearest):  # type: ignore[no-untyped-def]
    """``value −= radius`` in place and ``nearest = np.minimum.reduce(value, axis=1)``."""
    n, m = value.shape
    for i in range(n):
        low = value[i, 0] - radius
        value[i, 0] = low
        for j in range(1, m):
            x = value[i, j] - radius
            value[i, j] = x
            if x != x or x < low:
                low = x
        nearest[i] = low


@kernel
def record_clearance(nearest, idx, frozen, min_clearance, hit):  # type: ignore[no-untyped-def]
    """Lower ``min_clearance[idx]`` to ``nearest`` (``np.minimum``); fill ``hit``, the
    robots not already frozen that touch an obstacle; True if any does."""
    anyhit = False
    for k in range(nearest.shape[0]):
        r = idx[k]
        min_clearance[r] = _minimum(min_clearance[r], nearest[k])
        hit[k] = nearest[k] <= 0.0 and not frozen[k]
        anyhit = anyhit or hit[k]
    return anyhit


@kernel
def _minimum(a, b):  # type: ignore[no-untyped-def]
    if a != a or b != b:
        return np.nan
    return a if a <= b else b
