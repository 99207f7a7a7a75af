"""The engine's collision check: clearances after a step, shared with the next step.

The distances measured at the robots' new positions serve twice: the collision
check and running minimum clearance here, and the controller's clearances at the
next step (:class:`~sandbox.core.world.KnownClearance`), so a step measures them
once.  With numba the bookkeeping runs as two kernels of
:mod:`sandbox.sim.stats_compiled` with the numpy code's numbers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel

from sandbox.core.compiled import numba_enabled
from sandbox.core.constants import CLEARANCE_REACH
from sandbox.core.geometry.packed import PackedObstacles
from sandbox.core.types import Array, BoolArray
from sandbox.core.world import KnownClearance, Obstacle
from sandbox.sim import stats_compiled
from sandbox.sim.groups import Group
from sandbox.sim.stats import RunStats

__all__ = ["clearance_after", "collision_cutoff", "initial_clearance"]


def collision_cutoff(g: Group) -> float:
    """Clearance up to which the step's distances are exact (shared with the controller)."""
    params = g.controller_params
    fld = g.controller.field(params if isinstance(params, BaseModel) else params[0])
    return max(CLEARANCE_REACH, fld.D if fld is not None else CLEARANCE_REACH)


def initial_clearance(
    packed: PackedObstacles, positions: Array, radii: Array, stats: RunStats
) -> None:
    """Lower ``stats.min_clearance`` to the clearances at the start."""
    if packed.m:
        clear = packed.distance(positions).value.min(axis=1) - radii
        np.minimum(stats.min_clearance, clear, out=stats.min_clearance)


def clearance_after(
    packed: PackedObstacles,
    q: Array,
    *,
    radius: float,
    reach: float,
    idx: npt.NDArray[np.intp],
    frozen: BoolArray,
    stats: RunStats,
    t_next: float,
    obstacles: Sequence[Obstacle],
) -> tuple[BoolArray | None, KnownClearance]:
    """Collisions of the batch ``idx`` at its new centres ``q`` (None: none), recorded
    in ``stats``; the clearances for the next step, exact up to ``reach``.

    Args:
        packed: the obstacles at ``t_next``.
        radius: the robots' radius (clearance = distance − radius).
        reach: the clearance up to which the answer must be exact.
        frozen: robots already stopped by a collision (never hit again).
    """
    dist = packed.distance(q, cutoff=reach + radius)
    exact = packed.exact_for(q.shape[0])
    value = dist.value
    compiled = numba_enabled()
    if compiled:
        nearest = np.empty(q.shape[0])
        stats_compiled.clearances(value, radius, nearest)
    else:
        value -= radius  # this call owns the answer: clearances in place
        nearest = np.minimum.reduce(value, axis=1)
    if not exact:
        # Beyond the cutoff a clearance is only a lower bound: make it exact where
        # it would lower the running minimum.
        rough = (nearest > reach) & (nearest < stats.min_clearance[idx])
        if rough.any():
            nearest[rough] = packed.distance(q[rough]).value.min(axis=1) - radius
    if compiled:
        hit = np.empty(q.shape[0], dtype=bool)
        touched = stats_compiled.record_clearance(nearest, idx, frozen, stats.min_clearance, hit)
    else:
        stats.min_clearance[idx] = np.minimum(stats.min_clearance[idx], nearest)
        hit = (nearest <= 0.0) & ~frozen
        touched = hit.any()
    if touched:
        for k in np.flatnonzero(hit):
            stats.collide(int(idx[k]), t_next, obstacles[int(np.argmin(value[k]))].id)
    return (hit if touched else None), KnownClearance(q, dist, np.inf if exact else reach)
