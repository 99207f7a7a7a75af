"""Bounded recordings for the live plots and the trails.

:class:`Decimating` keeps a whole run in bounded memory: when full it drops every
other sample and from then on records every second one (and so on), so the plots
always span ``t = 0`` to now.  :class:`Trail` keeps the most recent robot
positions with a global index, so the scene can draw finished chunks once.
:func:`plot_rows` is what the plots record of each robot at one moment
(:data:`PLOT_COLUMNS`), :func:`telemetry_of` a robot's row of the last step's telemetry.
"""

from __future__ import annotations

import numpy as np

from sandbox.core.geometry import stack_distances
from sandbox.core.types import Array, Telemetry
from sandbox.sim.engine import Setup, Simulation

__all__ = ["PLOT_COLUMNS", "Decimating", "Trail", "plot_rows", "telemetry_of"]

#: Plot columns per robot.
PLOT_COLUMNS = ("t", "V", "clearance", "speed", "max_speed", "stage", "distance")


class Decimating:
    """Rows of ``width`` floats, at most ``capacity`` of them, evenly thinned."""

    def __init__(self, width: int, capacity: int = 1200) -> None:
        self.width = width
        self.capacity = max(4, capacity - capacity % 2)
        self._data = np.full((self.capacity, width), np.nan)
        self._n = 0
        self._stride = 1
        self._skipped = 0
        self._latest: Array | None = None

    def __len__(self) -> int:
        return self._n

    def append(self, row: Array) -> None:
        self._latest = np.asarray(row, dtype=float)
        self._skipped += 1
        if self._skipped < self._stride:
            return
        self._skipped = 0
        if self._n == self.capacity:
            half = self.capacity // 2
            self._data[:half] = self._data[0 : self.capacity : 2]
            self._data[half:] = np.nan
            self._n = half
            self._stride *= 2
        self._data[self._n] = row
        self._n += 1

    def columns(self) -> Array:
        """``(width, n)`` recorded data, oldest first, ending with the latest row."""
        rows = self._data[: self._n]
        if self._skipped and self._latest is not None:
            rows = np.vstack([rows, self._latest])
        return rows.T.copy()

    def last(self) -> Array | None:
        return None if self._n == 0 else self._data[self._n - 1].copy()

    def clear(self) -> None:
        self._data[:] = np.nan
        self._n = 0
        self._stride = 1
        self._skipped = 0
        self._latest = None


class Trail:
    """Recent positions of one robot; ``first``/``total`` are global point indices."""

    def __init__(self, dim: int, capacity: int = 20000, min_step: float = 0.0) -> None:
        self.dim = dim
        self.capacity = capacity
        self.min_step = min_step
        self._points = np.zeros((capacity, dim))
        self.first = 0
        self.total = 0

    def append(self, p: Array) -> bool:
        """Record ``p`` if it moved at least ``min_step``; True if recorded."""
        if self.total > self.first:
            last = self._points[(self.total - 1) % self.capacity]
            if float(np.linalg.norm(p - last)) < self.min_step:
                return False
        self._points[self.total % self.capacity] = p
        self.total += 1
        self.first = max(self.first, self.total - self.capacity)
        return True

    def points(self, start: int, stop: int | None = None) -> Array:
        """Points with global indices ``start ≤ i < stop`` (clipped to what is kept)."""
        stop = self.total if stop is None else min(stop, self.total)
        start = max(start, self.first)
        if stop <= start:
            return np.zeros((0, self.dim))
        idx = np.arange(start, stop) % self.capacity
        return self._points[idx].copy()

    def clear(self) -> None:
        self.first = 0
        self.total = 0


def telemetry_of(sim: Simulation, i: int) -> tuple[Telemetry, int] | None:
    """``(Telemetry, row)`` of robot ``i`` from ``sim``'s last step, if any."""
    for gi, g in enumerate(sim.groups):
        if i in g.members:
            tel = sim.telemetry[gi]
            return None if tel is None else (tel, g.members.index(i))
    return None


def plot_rows(sim: Simulation, setup: Setup) -> Array:
    """One row of :data:`PLOT_COLUMNS` per robot of ``setup`` at ``sim``'s time: the
    Lyapunov value, clearance, speed and its bound, stage, and distance (to the goal,
    or what the controller tracks)."""
    pos = sim.positions()
    speed = np.linalg.norm(sim.velocities(), axis=1)
    shapes, _, _ = setup.world.shapes_at(sim.t)
    radii = np.array([float(r.model_params.radius) for r in setup.robots])
    dist = np.linalg.norm(pos - sim.goals(), axis=1)
    if shapes:
        clear = stack_distances(shapes, pos).value.min(axis=1) - radii
    else:
        clear = np.full(len(pos), np.nan)
    rows = np.full((len(setup.robots), len(PLOT_COLUMNS)), np.nan)
    for i, r in enumerate(setup.robots):
        tel = telemetry_of(sim, i)
        v = float(tel[0].lyapunov[tel[1]]) if tel is not None else np.nan
        stage = float(tel[0].stage[tel[1]]) if tel is not None else np.nan
        bound = r.model_params.limits.max_speed
        near = dist[i]
        if r.controller.tracked is not None and tel is not None:
            scalars = tel[0].scalars
            if r.controller.tracked in scalars:
                near = float(scalars[r.controller.tracked][tel[1]])
        rows[i] = [sim.t, v, clear[i], speed[i], np.nan if bound is None else bound, stage, near]
    return rows
