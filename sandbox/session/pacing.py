"""The session loop's clock: one published frame per interval, the rest for stepping.

At speed ``s×`` the loop owes ``s·(wall time)/dt`` steps per frame interval
(:meth:`sandbox.session.state.SessionState.advance` keeps that debt).  Each iteration
takes every step owed within :meth:`Pacer.budget` (the interval less what
publishing a frame has been costing), then publishes *one* frame.  When the
simulation cannot keep up the interval stretches (fewer frames, up to
``1/min_fps``), so the cost of publishing is spread over more steps; it shrinks
back once the debt is paid.

:class:`LoopStats` separates what the UI costs from what the engine costs: wall
time per iteration, the part spent inside ``Simulation.step``, and the rest (UI
overhead: applying commands, bookkeeping, sampling, publishing).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

__all__ = ["UI_SHARE", "LoopStats", "Pacer"]

#: The largest share of the wall time frames may take while the engine is behind.
UI_SHARE = 0.3


@dataclass(frozen=True)
class LoopStats:
    """Cumulative loop figures; subtract two snapshots for an interval."""

    iterations: int = 0
    busy_s: float = 0.0
    engine_s: float = 0.0
    steps: int = 0

    def __sub__(self, other: LoopStats) -> LoopStats:
        return LoopStats(
            self.iterations - other.iterations,
            self.busy_s - other.busy_s,
            self.engine_s - other.engine_s,
            self.steps - other.steps,
        )

    @property
    def ui_ms_per_frame(self) -> float:
        """Wall ms per iteration outside ``Simulation.step``."""
        n = max(1, self.iterations)
        return (self.busy_s - self.engine_s) * 1e3 / n

    @property
    def engine_ms_per_step(self) -> float:
        return self.engine_s * 1e3 / max(1, self.steps)


class Pacer:
    """Frame interval and stepping budget of one session loop (loop thread only).

    Args:
        fps: the frame rate aimed for when the simulation keeps up.
        min_fps: the lowest frame rate the interval may stretch to.
    """

    def __init__(self, fps: float = 60.0, min_fps: float = 12.0) -> None:
        self.base = 1.0 / fps
        self.longest = 1.0 / min(min_fps, fps)
        self.interval = self.base
        self.publish_s = 0.002  # running estimate of a frame's non-stepping cost
        self._lock = threading.Lock()
        self._stats = LoopStats()

    def budget(self) -> float:
        """Wall seconds the next iteration may spend stepping."""
        return max(0.5 * self.interval, self.interval - self.publish_s - 0.001)

    def record(self, busy_s: float, engine_s: float, steps: int) -> None:
        """One iteration took ``busy_s`` of which ``engine_s`` inside the engine."""
        overhead = max(0.0, busy_s - engine_s)
        self.publish_s = 0.9 * self.publish_s + 0.1 * overhead
        with self._lock:
            s = self._stats
            self._stats = LoopStats(
                s.iterations + 1, s.busy_s + busy_s, s.engine_s + engine_s, s.steps + steps
            )

    def adapt(self, behind: bool) -> None:
        """Stretch the interval while the simulation falls behind, else shrink it back.

        While it falls behind, a frame's own cost is also held to :data:`UI_SHARE`
        of the interval, so the engine keeps the rest of the wall time.
        """
        if behind:
            floor = min(self.longest, self.publish_s / UI_SHARE)
            self.interval = min(self.longest, max(self.interval * 1.1, floor))
        else:
            self.interval = max(self.base, self.interval * 0.97)

    def stats(self) -> LoopStats:
        with self._lock:
            return self._stats
