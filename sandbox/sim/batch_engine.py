"""The batch engine of the basin maps: :class:`BatchSimulation` and compaction.

:class:`BatchSimulation` is :class:`~sandbox.sim.engine.Simulation` with the
per-robot Python loops replaced by per-target vectorised ones (same results);
:func:`compact` rebuilds a batch without its finished robots; :func:`harvest`
copies robots' outcomes into per-start arrays.  See :mod:`sandbox.sim.batch`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from sandbox.core.types import Array, BoolArray
from sandbox.core.world import WorldView
from sandbox.sim.engine import Group, Simulation

__all__ = ["BatchSimulation", "compact", "harvest", "slice_memory"]

IntArray = npt.NDArray[np.int64]


class BatchSimulation(Simulation):
    """:class:`Simulation` with per-target (not per-robot) goal look-ups.

    Same results as the base class; only the Python loops over robots that the
    base class runs every step are replaced by loops over distinct target ids.
    """

    def _targets(self) -> tuple[list[str], IntArray, BoolArray]:
        cache = getattr(self, "_target_cache", None)
        if cache is None:
            ids = sorted({r.target for r in self.setup.robots})
            index = {tid: k for k, tid in enumerate(ids)}
            idx = np.array([index[r.target] for r in self.setup.robots], dtype=np.int64)
            static = np.array([self.setup.world.targets[t].motion.is_static for t in ids])
            cache = (ids, idx, static[idx])
            self._target_cache = cache
        return cache

    def goals(self) -> Array:
        ids, idx, _ = self._targets()
        w = self.setup.world
        per_target = np.array([w.targets[t].at(self.t).position for t in ids], dtype=float)
        return per_target[idx]

    def done(self) -> bool:
        if self.t >= self.setup.config.duration - 1e-9:
            return True
        return bool(np.all(self.finished()))

    def finished(self) -> BoolArray:
        """``(n,)`` robots done in :meth:`Simulation.done`'s sense."""
        _, _, static = self._targets()
        tol = self.setup.config.goal_tolerance
        speed = np.linalg.norm(self.velocities(), axis=1)
        resting = (self.distances_to_goal() <= tol) & (speed <= tol) & static
        return self.collided | resting

    def _view(self, g: Group, t: float) -> WorldView:
        views: dict[int, tuple[tuple[str, ...], IntArray]] | None
        views = getattr(self, "_view_index", None)
        if views is None:
            views = {}
            self._view_index = views
        key = id(g)
        if key not in views:
            ids = tuple(sorted(set(g.targets)))
            index = {tid: k for k, tid in enumerate(ids)}
            views[key] = (ids, np.array([index[tid] for tid in g.targets], dtype=np.int64))
        ids, idx = views[key]
        p = g.model_params
        view = self.setup.world.view(
            t,
            ids,
            radius=float(getattr(p, "radius", 0.0)),
            sensor_range=float(getattr(p, "sensor_range", np.inf)),
            limits=g.limits,
            dt=self.setup.config.dt,
        )
        if len(ids) == 1:
            n = idx.size
            return replace(
                view,
                goal=np.repeat(view.goal, n, axis=0),
                goal_velocity=np.repeat(view.goal_velocity, n, axis=0),
                goal_accel=np.repeat(view.goal_accel, n, axis=0),
            )
        return replace(
            view,
            goal=view.goal[idx],
            goal_velocity=view.goal_velocity[idx],
            goal_accel=view.goal_accel[idx],
        )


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


def compact(sim: BatchSimulation, keep: BoolArray) -> BatchSimulation | None:
    """A new simulation continuing the robots ``keep`` of ``sim`` from its state."""
    n = len(sim.setup.robots)
    if len(sim.groups) != 1 or sim.groups[0].members != tuple(range(n)):
        return None
    memory = slice_memory(sim.memory[0], keep, n)
    if memory is None:
        return None
    x = sim.x[0]
    robots = tuple(replace(sim.setup.robots[i], x0=x[i].copy()) for i in np.flatnonzero(keep))
    new = BatchSimulation(replace(sim.setup, robots=robots), record=False)
    new.t = sim.t
    new.steps = sim.steps
    new.memory[0] = memory
    for name in (
        "time_to_goal",
        "min_clearance",
        "path_length",
        "max_speed",
        "max_accel",
        "trapped_events",
    ):
        setattr(new, name, getattr(sim, name)[keep].copy())
    return new


def harvest(
    sim: BatchSimulation,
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
