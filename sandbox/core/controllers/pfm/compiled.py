"""The compiled step of the standard law (2.1.6), used with numba.

The same law as :func:`sandbox.core.controllers.pfm.controller.step`, whose numpy code stays
the reference (``tests/sim/test_engine_fast.py`` compares both paths to the last bit):
after the repulsion (2.1.5) of :func:`~sandbox.core.fields.barrier_compiled.log_barrier_sum`,
one kernel computes ``Pa`` (2.1.3), the command, ``V`` of Lemma 2.3.3 and
Definition 7 per robot, instead of ≈ 20 small numpy calls.  It performs the numpy
code's floating-point operations in the same order.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.compiled import kernel
from sandbox.core.fields.barrier_compiled import log_barrier_sum
from sandbox.core.types import Array, BoolArray, RobotState
from sandbox.core.world import WorldView

__all__ = ["law", "standard_law"]


@kernel
def law(q, v, goal, pr, gr, k1, xi, sigma, was_trapped, pa, u, V, trapped, entered):  # type: ignore[no-untyped-def]
    """Fill ``pa``, ``u``, ``V``, ``trapped`` and ``entered`` for every robot.

    ``pr``/``gr``: ``Pr`` and ``∇Pr`` at the robots; ``was_trapped``: last step's flags.
    """
    n, dim = q.shape
    dk = 2.0 * k1
    for i in range(n):
        s = 0.0
        vv = 0.0
        uu = 0.0
        for k in range(dim):
            e = q[i, k] - goal[i, k]
            s = s + e * e if k else e * e
            f = -(dk * e + gr[i, k])
            uk = f - xi * v[i, k]
            u[i, k] = uk
            vv = vv + v[i, k] * v[i, k] if k else v[i, k] * v[i, k]
            uu = uu + uk * uk if k else uk * uk
        pa[i] = k1 * s
        V[i] = (pa[i] + pr[i]) + 0.5 * vv
        speed = math.sqrt(vv)
        at_rest = pr[i] > 0.0 and speed <= sigma and math.sqrt(uu) <= sigma
        trapped[i] = at_rest or (was_trapped[i] and speed <= 10.0 * sigma)
        entered[i] = trapped[i] and not was_trapped[i]


def standard_law(
    state: RobotState,
    world: WorldView,
    k1: float,
    k2: float,
    D: float,
    xi: float,
    sigma: float,
    was_trapped: BoolArray,
) -> tuple[Array, Array, Array, Array, BoolArray, BoolArray]:
    """``(Pa, Pr, u1, V, trapped, entered)`` of (2.1.6) and Definition 7, compiled."""
    q, v = state.position, state.velocity
    n, dim = q.shape
    dist = world.clearance(q, cutoff=D)
    pr, gr = log_barrier_sum(dist.value, dist.normal, 0.0, D, k2)
    goal = world.goal
    if goal.ndim == 1:
        goal = np.broadcast_to(goal, q.shape)
    pa, u, V = np.empty(n), np.empty((n, dim)), np.empty(n)
    trapped, entered = np.empty(n, dtype=bool), np.empty(n, dtype=bool)
    law(q, v, goal, pr, gr, k1, xi, sigma, was_trapped, pa, u, V, trapped, entered)
    return pa, pr, u, V, trapped, entered
