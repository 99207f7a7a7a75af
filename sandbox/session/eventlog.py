"""The run's event log: what one simulation step made happen, as lines for the panel.

:func:`step_events` compares a :class:`~sandbox.sim.engine.Simulation` after a step with
what it was before (collided, goal reached) and reads its controllers' telemetry
events (trapped, switched, …); a controller's event of one robot is logged at most
once a second of simulated time (:class:`RateLimit`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from sandbox.core.types import BoolArray
from sandbox.sim.engine import Simulation

__all__ = ["RateLimit", "step_events"]


@dataclass
class RateLimit:
    """The last simulated time each ``(robot, event)`` was logged."""

    last: dict[tuple[int, str], float] = field(default_factory=dict)

    def allow(self, key: tuple[int, str], t: float, every: float = 1.0) -> bool:
        prev = self.last.get(key)
        if prev is not None and t - prev < every:
            return False
        self.last[key] = t
        return True


def step_events(
    sim: Simulation, ids: Sequence[str], collided: BoolArray, reached: BoolArray, limit: RateLimit
) -> list[str]:
    """The lines of the step ``sim`` just took; ``collided``/``reached``: before it.

    Every step calls this: each test is an ``.any()`` first (``flatnonzero`` costs more
    when nothing happened).
    """
    out: list[str] = []
    hit_now = sim.collided & ~collided
    if hit_now.any():
        for i in np.flatnonzero(hit_now).tolist():
            hit = sim.collision_obstacle[i]
            out.append(f"t = {sim.t:.2f} s: **{ids[i]} collided** with {hit}")
    arrived = np.isfinite(sim.time_to_goal) & ~reached
    if arrived.any():
        for i in np.flatnonzero(arrived).tolist():
            out.append(f"t = {sim.t:.2f} s: {ids[i]} reached its goal")
    for gi, g in enumerate(sim.groups):
        for name, flags in sim.events(gi).items():
            if not flags.any():
                continue
            for k in np.flatnonzero(flags):
                r = g.members[int(k)]
                if limit.allow((r, name), sim.t):
                    out.append(f"t = {sim.t:.2f} s: {ids[r]} {name.replace('_', ' ')}")
    return out
