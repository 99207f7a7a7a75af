"""What a run measures about each robot, updated by the engine every step."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from sandbox.core.compiled import numba_enabled
from sandbox.core.robots.limits import LIMIT_NAMES, StepUsage
from sandbox.core.rows import row_norm
from sandbox.core.types import Array, BoolArray, RobotState, Telemetry
from sandbox.sim import stats_compiled

__all__ = ["MOVING_TARGET_DWELL", "RunStats", "dwell_times", "with_usage"]

#: Default dwell (s) for a moving target when ``sim.dwell_time`` is null.
MOVING_TARGET_DWELL = 2.0


def dwell_times(dwell_time: float | None, static_target: BoolArray) -> Array:
    """Per-robot dwell: ``dwell_time``, or 0 for a static and 2 s for a moving target."""
    if dwell_time is not None:
        return np.full(static_target.shape, float(dwell_time))
    return np.where(static_target, 0.0, MOVING_TARGET_DWELL)


@dataclass
class RunStats:
    """Per-robot outcome of a run so far (arrays in setup order).

    Attributes:
        collided, collision_time, collision_obstacle: the first collision, if any.
        time_to_goal: when the robot reached its target (NaN before).  With a dwell of
            0, the first time within ``goal_tolerance`` (the start included); with a
            dwell ``T > 0``, the start of the first stay within tolerance that began
            after ``t = 0`` and lasted ``T`` (set once the stay has lasted ``T``).
        dwell: per-robot dwell time ``T`` (s), see :func:`dwell_times`.
        inside_since: start of the current stay within tolerance (NaN outside, and
            while a robot that started within tolerance has not yet left it).
        max_turn_rate, max_wheel_speed: peak ``|ω|`` and wheel speed (NaN for a model
            without a heading or wheels; :mod:`sandbox.core.robots.limits`).
        limit_steps: ``(n, 4)`` steps at which each limit of
            :data:`~sandbox.core.robots.limits.LIMIT_NAMES` was active.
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
    dwell: Array
    inside_since: Array
    armed: BoolArray
    max_turn_rate: Array
    max_wheel_speed: Array
    limit_steps: npt.NDArray[np.int64]

    @classmethod
    def empty(cls, n: int, dwell: Array | None = None) -> RunStats:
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
            np.zeros(n) if dwell is None else np.asarray(dwell, dtype=float).copy(),
            np.full(n, np.nan),
            np.zeros(n, dtype=bool),
            np.full(n, np.nan),
            np.full(n, np.nan),
            np.zeros((n, len(LIMIT_NAMES)), dtype=np.int64),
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
            self.dwell[rows],
            self.inside_since[rows],
            self.armed[rows],
            self.max_turn_rate[rows],
            self.max_wheel_speed[rows],
            self.limit_steps[rows],
        )

    def collide(self, robot: int, t: float, obstacle: str) -> None:
        self.collided[robot] = True
        self.collision_time[robot] = t
        self.collision_obstacle[robot] = obstacle

    def reach(self, within: BoolArray, t: float) -> None:
        """Update the times to goal with the robots ``within`` tolerance at ``t``."""
        instant = self.dwell <= 0.0
        newly = within & np.isnan(self.time_to_goal) & instant
        if newly.any():
            self.time_to_goal[newly] = t
        if instant.all():
            return
        stay = ~instant
        self.inside_since[stay & ~within] = np.nan
        self.armed |= stay & ~within
        start = stay & within & self.armed & np.isnan(self.inside_since)
        self.inside_since[start] = t
        done = stay & within & np.isnan(self.time_to_goal)
        done &= t - self.inside_since >= self.dwell - 1e-9
        if done.any():
            self.time_to_goal[done] = self.inside_since[done]

    def reached(self, within: BoolArray) -> BoolArray:
        """Success: with a dwell, the target was reached (see ``time_to_goal``); with
        none, the robot is ``within`` tolerance now.  Never after a collision."""
        ok = np.where(self.dwell > 0.0, np.isfinite(self.time_to_goal), within)
        out: BoolArray = ok & ~self.collided
        return out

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

    def account(
        self,
        idx: npt.NDArray[np.intp],
        before: RobotState,
        after: RobotState,
        applied: Array,
        frozen: BoolArray,
        trapped: BoolArray | None,
        used: StepUsage,
    ) -> None:
        """:meth:`after_step` and :meth:`after_usage` of one step, in one compiled pass
        when numba is enabled (:mod:`sandbox.sim.stats_compiled`, same bits)."""
        if not numba_enabled():
            self.after_step(idx, before, after, applied, frozen, trapped)
            self.after_usage(idx, used)
            return
        stats_compiled.account(
            idx, before.position, after.position, after.velocity, applied, frozen,
            _NO_TRAPS if trapped is None else trapped, used.turn_rate, used.wheel_speed,
            used.active, self.path_length, self.max_speed, self.max_accel,
            self.trapped_events, self.max_turn_rate, self.max_wheel_speed, self.limit_steps,
        )  # fmt: skip

    def after_usage(self, idx: npt.NDArray[np.intp], used: StepUsage) -> None:
        """Peak turn rate and wheel speed, and the steps at a limit, of the batch ``idx``."""
        self.max_turn_rate[idx] = np.fmax(self.max_turn_rate[idx], used.turn_rate)
        self.max_wheel_speed[idx] = np.fmax(self.max_wheel_speed[idx], used.wheel_speed)
        self.limit_steps[idx] += used.active


_LIMIT_BITS = 2.0 ** np.arange(len(LIMIT_NAMES))
_NO_TRAPS = np.zeros(0, dtype=bool)
_NO_TRAPS.flags.writeable = False


def with_usage(tel: Telemetry, used: StepUsage) -> Telemetry:
    """``tel`` plus the model's ``turn_rate`` and ``wheel_speed`` (where it has them)
    and ``limits_active``, a bit mask of the limits active this step (bit ``k`` for
    ``LIMIT_NAMES[k]``: 1 speed, 2 accel, 4 turn rate, 8 wheel speed), so the trace
    records them (a scalar, not an event: the browser's log stays readable)."""
    scalars = dict(tel.scalars)
    for name, value in (("turn_rate", used.turn_rate), ("wheel_speed", used.wheel_speed)):
        if np.isfinite(value).any():
            scalars[name] = value
    scalars["limits_active"] = used.active @ _LIMIT_BITS
    return replace(tel, scalars=scalars)
