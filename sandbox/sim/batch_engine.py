"""Helpers of the basin maps' batch runs: compaction and harvesting.

A basin map is one :class:`~sandbox.sim.engine.Simulation` of many robots that
share a model, a controller and its gains (one numpy batch).  :func:`compact`
continues it without its finished robots (:meth:`Simulation.subset`);
:func:`harvest` copies robots' outcomes into per-start arrays.  See
:mod:`sandbox.sim.batch`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from sandbox.core.types import Array, BoolArray
from sandbox.sim.engine import Simulation, slice_memory

__all__ = ["compact", "harvest", "slice_memory"]

IntArray = npt.NDArray[np.int64]


def compact(sim: Simulation, keep: BoolArray) -> Simulation | None:
    """A new simulation continuing the robots ``keep`` of ``sim`` from its state."""
    return sim.subset(keep)


def harvest(
    sim: Simulation,
    which: BoolArray,
    alive: IntArray,
    final: Array,
    speed_end: Array,
    collided: Array,
    ttg: Array,
) -> None:
    """Copy the outcome of ``sim``'s robots ``which`` into the per-start arrays."""
    rows = alive[which]
    final[rows] = sim.positions()[which]
    speed_end[rows] = np.linalg.norm(sim.velocities()[which], axis=1)
    collided[rows] = sim.collided[which]
    ttg[rows] = sim.time_to_goal[which]
