"""Pieces several controllers share: the standard field and Lyapunov function."""

from __future__ import annotations

import numpy as np

from sandbox.core.potentials import Field, attractive, composite, repulsive
from sandbox.core.types import Array, RobotState
from sandbox.core.world import WorldView

__all__ = ["clip_norm", "kinetic", "standard_field"]


def standard_field(
    q: Array, goal: Array, world: WorldView, k1: float, k2: float, D: float
) -> tuple[Field, Field, Field]:
    """``Pa = k1‖q − qg‖²`` (2.1.3), ``Pr`` (2.1.5) with gain ``k2`` and range ``D``.

    Returns ``(Pa, Pr, P)`` at the points ``q`` ``(N, dim)`` for the robot's radius.
    """
    pa = attractive(q, goal, k1)
    pr = repulsive(world.clearance(q, cutoff=D), D, k2)
    return pa, pr, composite(pa, pr)


def kinetic(state: RobotState) -> Array:
    """``½‖v‖²`` per robot."""
    v = state.velocity
    return 0.5 * np.einsum("ij,ij->i", v, v)


def clip_norm(x: Array, bound: float | None) -> Array:
    """Scale rows of ``x`` down to norm ``bound`` (no-op for ``None``)."""
    if bound is None:
        return x
    n = np.linalg.norm(x, axis=1, keepdims=True)
    return x * np.minimum(1.0, bound / np.maximum(n, 1e-300))
