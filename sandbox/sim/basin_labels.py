"""The labels of a basin map and the :class:`BasinMap` record (see :mod:`sandbox.sim.batch`).

:func:`label_outcomes` turns the end states of the simulated starts into
:data:`LABELS` codes; the rules are listed in :mod:`sandbox.sim.batch`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from sandbox.core.types import Array, BoolArray

__all__ = [
    "BLOCKED",
    "COLLIDED",
    "LABELS",
    "REACHED",
    "STALLED",
    "TIMEOUT",
    "TRAPPED",
    "BasinMap",
    "label_outcomes",
]

IntArray = npt.NDArray[np.int64]

LABELS: tuple[str, ...] = ("reached", "trapped", "stalled", "collided", "timeout", "blocked")
REACHED, TRAPPED, STALLED, COLLIDED, TIMEOUT, BLOCKED = range(len(LABELS))


def label_outcomes(
    final: Array,
    speed_end: Array,
    collided: BoolArray,
    goal: Array,
    goal_tolerance: float,
    minima: Array,
    trap_tolerance: float,
    reached: BoolArray | None = None,
) -> tuple[IntArray, IntArray]:
    """Label codes ``(n,)`` of ``n`` simulated starts, and the trapping minimum (or -1).

    ``final`` ``(n, dim)`` end positions, ``speed_end`` their speeds, ``collided``
    the engine's collision flags, ``minima`` ``(K, dim)`` the field's local minima.
    ``reached``: the engine's success flags for a target with a dwell time (then
    they, not the final distance, decide ``reached``).
    """
    n = final.shape[0]
    lab = np.full(n, TIMEOUT, dtype=np.int64)
    trap = np.full(n, -1, dtype=np.int64)
    at_goal = np.linalg.norm(final - goal, axis=1) <= goal_tolerance
    if reached is not None:
        at_goal = reached & ~collided
    resting = speed_end <= 0.1 * goal_tolerance
    if minima.shape[0]:
        dmin = np.linalg.norm(final[:, None, :] - minima[None, :, :], axis=2)
        nearest = dmin.argmin(axis=1)
        near = dmin[np.arange(n), nearest] <= trap_tolerance
    else:
        nearest = np.zeros(n, dtype=np.int64)
        near = np.zeros(n, dtype=bool)
    lab[resting & ~at_goal] = STALLED
    # Near a minimum counts whatever the speed: a robot chattering around a kink
    # minimum (sharp concave corner) is as trapped as one at rest.
    is_trap = ~at_goal & near
    lab[is_trap] = TRAPPED
    trap[is_trap] = nearest[is_trap]
    lab[at_goal] = REACHED
    lab[collided] = COLLIDED
    return lab, trap


@dataclass(frozen=True)
class BasinMap:
    """Outcome per start cell.  Arrays are ``(ny, nx)``: row ``j`` is ``y = ys[j]``.

    Attributes:
        labels: codes into :data:`LABELS`.
        trap: index into ``minima`` for ``trapped`` cells, else -1.
        time_to_goal: when the goal was reached (NaN if never; see
            :class:`~sandbox.sim.stats.RunStats`).
        final: ``(ny, nx, dim)`` final positions (NaN for blocked cells).
        minima: ``(K, dim)`` local minima used for the ``trapped`` label.
        plane: ``z`` of the start plane in 3-D, else ``None``.
        robot_steps: robot-steps actually simulated; ``wall_time_s`` and
            ``cpu_time_s`` (process CPU time) of the batch.
    """

    scenario: str
    robot: str
    controller: str
    xs: Array
    ys: Array
    plane: float | None
    labels: IntArray
    trap: IntArray
    time_to_goal: Array
    final: Array
    minima: Array
    duration: float
    dt: float
    steps: int
    robot_steps: int
    wall_time_s: float
    trap_tolerance: float
    cpu_time_s: float = math.nan

    @property
    def counts(self) -> dict[str, int]:
        return {name: int(np.count_nonzero(self.labels == k)) for k, name in enumerate(LABELS)}

    def label_names(self) -> list[list[str]]:
        return [[LABELS[int(c)] for c in row] for row in self.labels]

    @property
    def robot_steps_per_s(self) -> float:
        return self.robot_steps / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def to_json(self) -> dict[str, Any]:
        def num(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        return {
            "scenario": self.scenario,
            "robot": self.robot,
            "controller": self.controller,
            "grid": {
                "x": [float(x) for x in self.xs],
                "y": [float(y) for y in self.ys],
                "z": self.plane,
                "rows": "labels[j][i] is the start (x[i], y[j])",
            },
            "label_names": list(LABELS),
            "labels": self.label_names(),
            "trap_index": [[int(k) if k >= 0 else None for k in row] for row in self.trap],
            "time_to_goal": [[num(v) for v in row] for row in self.time_to_goal],
            "local_minima": [[float(c) for c in m] for m in self.minima],
            "trap_tolerance": self.trap_tolerance,
            "counts": self.counts,
            "duration": self.duration,
            "dt": self.dt,
            "steps": self.steps,
            "robot_steps": self.robot_steps,
            "wall_time_s": num(self.wall_time_s),
            "cpu_time_s": num(self.cpu_time_s),
            "robot_steps_per_s": num(self.robot_steps_per_s),
        }
