"""What a robot model's step used of its limits: turn rate, wheel speeds, flags.

:func:`step_usage` measures a step ``x → x_next`` after the fact (the command is
held over the step, so the turn rate is ``Φ(θ' − θ)/dt`` exactly) and says which
of the model's bounds was active (the value at its bound, to a relative 1e-6):
``speed`` (v̄), ``accel`` (ā), ``turn_rate`` (ω̄) and ``wheel_speed`` (Ω, the
wheel speeds ``(|V| ± Lω/2)/r`` of (5.3.25)).  Values a model does not have are
NaN (a double integrator has no turn rate, a model without wheels no wheel speed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sandbox.core.rows import row_norm
from sandbox.core.types import Array, BoolArray

__all__ = ["LIMIT_NAMES", "StepUsage", "active", "wheel_speeds"]

#: The limits a step may hit, in the order of :attr:`StepUsage.active`.
LIMIT_NAMES = ("speed", "accel", "turn_rate", "wheel_speed")
_REL = 1e-6


@dataclass(frozen=True)
class StepUsage:
    """Per robot of a batch: ``turn_rate`` ``|ω|`` (rad/s), ``wheel_speed`` the larger
    wheel speed (rad/s), and ``active`` ``(N, 4)`` flags in :data:`LIMIT_NAMES` order."""

    turn_rate: Array
    wheel_speed: Array
    active: BoolArray


def active(value: Array, bound: float | None) -> BoolArray:
    """``value`` at (or beyond) ``bound``; all False without a bound."""
    if bound is None:
        return np.zeros(value.shape, dtype=bool)
    out: BoolArray = np.greater_equal(value, bound * (1.0 - _REL))  # NaN: False
    return out


def wheel_speeds(speed: Array, turn_rate: Array, radius: float, axle: float) -> Array:
    """The larger wheel speed ``(|v| + d|ω|/2)/r`` (rad/s) of (5.3.25)."""
    out: Array = (np.abs(speed) + 0.5 * axle * np.abs(turn_rate)) / radius
    return out


def usage(
    speed: Array,
    accel: Array,
    turn_rate: Array,
    wheel: Array,
    bounds: tuple[float | None, float | None, float | None, float | None],
) -> StepUsage:
    """Bundle the measured values with their active flags (``bounds`` in
    :data:`LIMIT_NAMES` order)."""
    values = (speed, accel, turn_rate, wheel)
    flags = np.zeros((speed.shape[0], len(values)), dtype=bool)
    for k, (v, b) in enumerate(zip(values, bounds, strict=True)):
        if b is not None:
            flags[:, k] = active(v, b)
    return StepUsage(turn_rate, wheel, flags)


def point_usage(
    v_next: Array, applied: Array, bounds: tuple[float | None, float | None]
) -> StepUsage:
    """A double integrator: speed ``‖v'‖``, acceleration ``‖u‖``; no turn rate or wheels."""
    nan = np.full(v_next.shape[0], np.nan)
    return usage(row_norm(v_next), row_norm(applied), nan, nan, (*bounds, None, None))
