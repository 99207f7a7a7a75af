"""Helpers of the basin maps' batch runs: compaction and harvesting.

A basin map is one :class:`~sandbox.sim.engine.Simulation` of many robots that
share a model, a controller and its gains (one numpy batch).  :func:`compact`
continues it without its finished robots (:meth:`Simulation.subset`);
:func:`harvest` copies robots' outcomes into per-start arrays.  See
:mod:`sandbox.sim.batch`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from sandbox.core.types import Array, BoolArray
from sandbox.sim.engine import Simulation

__all__ = ["BatchSimulation", "compact", "harvest", "slice_memory"]

IntArray = npt.NDArray[np.int64]

#: The batch runs use the engine itself: it evaluates each distinct target once.
BatchSimulation = Simulation


def slice_memory(memory: object, keep: BoolArray, n: int) -> object | None:
    """``memory`` with its per-robot rows ``keep``; ``None`` if it is not sliceable."""
    if not dataclasses.is_dataclass(memory) or isinstance(memory, type):
        return None
    changes = {}
    for f in dataclasses.fields(memory):
        value = getattr(memory, f.name)
        if isinstance(value, np.ndarray) and value.ndim >= 1:
            if value.shape[0] != n:
                return None
            changes[f.name] = value[keep]
        elif isinstance(value, list | tuple | dict):
            return None
    return replace(memory, **changes)  # type: ignore[type-var]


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
