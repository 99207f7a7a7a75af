"""What a run measures about each robot, updated by the engine every step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sandbox.core.rows import row_norm
from sandbox.core.types import Array, BoolArray, RobotState

__all__ = ["RunStats"]


@dataclass
class RunStats:
    """Per-robot outcome of a run so far (arrays in setup order).

    Attributes:
        collided, collision_time, collision_obstacle: the first collision, if any.
        time_to_goal: first time within ``goal_tolerance`` of the target (NaN before).
        min_clearance: the smallest clearance seen (exact).
        path_length, max_speed, max_accel: along the path (the applied acceleration).
        trapped_events: how often the controller reported entering a trap.
    """

    collided: BoolArray
    collision_time: Array
    collision_obstacle: list[str | None]
    time_to_goal: Array
    min_clearance: Array
    path_length: Array
    max_speed: Array
    max_accel: Array
    trapped_events: npt.NDArray[np.int64]

    @classmethod
    def empty(cls, n: int) -> RunStats:
        return cls(
            np.zeros(n, dtype=bool),
            np.full(n, np.nan),
            [None] * n,
            np.full(n, np.nan),
            np.full(n, np.inf),
            np.zeros(n),
            np.zeros(n),
            np.zeros(n),
            np.zeros(n, dtype=np.int64),
        )

    def copy(self) -> RunStats:
        return self.subset(np.ones(self.collided.size, dtype=bool))

    def subset(self, keep: BoolArray) -> RunStats:
        """The statistics of the robots ``keep``, copied."""
        rows = np.flatnonzero(keep)
        return RunStats(
            self.collided[rows],
            self.collision_time[rows],
            [self.collision_obstacle[i] for i in rows],
            self.time_to_goal[rows],
            self.min_clearance[rows],
            self.path_length[rows],
            self.max_speed[rows],
            self.max_accel[rows],
            self.trapped_events[rows],
        )

    def collide(self, robot: int, t: float, obstacle: str) -> None:
        self.collided[robot] = True
        self.collision_time[robot] = t
        self.collision_obstacle[robot] = obstacle

    def reach(self, within: BoolArray, t: float) -> None:
        """Record ``t`` as the time to goal of robots ``within`` tolerance for the first time."""
        newly = within & np.isnan(self.time_to_goal)
        if newly.any():
            self.time_to_goal[newly] = t

    def after_step(
        self,
        idx: npt.NDArray[np.intp],
        before: RobotState,
        after: RobotState,
        applied: Array,
        frozen: BoolArray,
        trapped: BoolArray | None,
    ) -> None:
        """Path length, peak speed and acceleration, traps of the batch ``idx``."""
        self.path_length[idx] += row_norm(after.position - before.position)
        self.max_speed[idx] = np.maximum(self.max_speed[idx], row_norm(after.velocity))
        accel = row_norm(applied)
        if frozen.any():
            accel[frozen] = 0.0
            if trapped is not None:
                trapped = trapped & ~frozen
        self.max_accel[idx] = np.maximum(self.max_accel[idx], accel)
        if trapped is not None and trapped.any():
            self.trapped_events[idx] += trapped
