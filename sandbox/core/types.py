"""Plain data shared by every core module: robot states, commands, telemetry.

Everything is *batched*: a leading axis of length ``N`` indexes robots that share
one model, one controller and one parameter set.  The single-robot engine uses
``N = 1``; basin maps use ``N = 4096``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

__all__ = [
    "Array",
    "BoolArray",
    "Command",
    "CommandKind",
    "RobotState",
    "Telemetry",
]

Array = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

CommandKind = Literal["accel", "twist"]


@dataclass(frozen=True)
class RobotState:
    """What a controller may observe of a batch of robots.

    Attributes:
        position: ``(N, dim)`` centre positions in metres.
        velocity: ``(N, dim)`` Cartesian velocities in m/s.
        heading: ``(N,)`` headings in radians for unicycle-type models, else ``None``.
    """

    position: Array
    velocity: Array
    heading: Array | None = None

    @property
    def n(self) -> int:
        return int(self.position.shape[0])

    @property
    def dim(self) -> int:
        return int(self.position.shape[1])

    @property
    def speed(self) -> Array:
        return np.linalg.norm(self.velocity, axis=1)


@dataclass(frozen=True)
class Command:
    """A controller's output for a batch.

    ``kind == "accel"``: ``value`` is ``(N, dim)`` acceleration (m/s²), the ``u1`` of
    the double-integrator laws.  ``kind == "twist"``: ``value`` is ``(N, 2)`` with
    columns forward speed ``v`` (m/s) and turn rate ``ω`` (rad/s).
    """

    kind: CommandKind
    value: Array


@dataclass(frozen=True)
class Telemetry:
    """What a controller reports about itself; data, never drawing.

    Every array has the batch axis first.  Missing points are NaN rows.

    Attributes:
        stage: ``(N,)`` integer index into ``stage_names``.
        stage_names: names of the controller's stages (``("A", "B")``).
        lyapunov: ``(N,)`` value of the controller's Lyapunov function.
        points: named ``(N, dim)`` points, e.g. ``planned_goal``, ``virtual_goal``.
        scalars: named ``(N,)`` numbers, e.g. ``VT`` or ``delta``.
        contours: named ``(N,)`` potential levels the UI should highlight; the key
            names the potential (``"repulsive"``, ``"composite"``, ``"attractive"``).
        events: names of events that happened this step, per robot (``(N,)`` bools).
        rings: ``(N,)`` radii of circles to draw about the point of the same name in
            ``points`` (e.g. the virtual circle of radius ``Ds`` about ``virtual_goal``).
        segments: named ``(N, K, 2, dim)`` line segments (start, end) to draw, NaN for
            absent ones (e.g. the links of the communication graph S(t), Ch. 6).
    """

    stage: npt.NDArray[np.int64]
    stage_names: tuple[str, ...]
    lyapunov: Array
    points: dict[str, Array] = field(default_factory=dict)
    scalars: dict[str, Array] = field(default_factory=dict)
    contours: dict[str, Array] = field(default_factory=dict)
    events: dict[str, BoolArray] = field(default_factory=dict)
    rings: dict[str, Array] = field(default_factory=dict)
    segments: dict[str, Array] = field(default_factory=dict)

    def row(self, i: int) -> dict[str, object]:
        """Robot ``i``'s telemetry as JSON-friendly Python values (NaN → ``None``)."""

        def clean(x: float) -> float | None:
            return None if not np.isfinite(x) else float(x)

        out: dict[str, object] = {
            "stage": self.stage_names[int(self.stage[i])] if self.stage_names else None,
            "lyapunov": clean(float(self.lyapunov[i])),
        }
        for name, pts in self.points.items():
            p = pts[i]
            out[name] = None if not np.all(np.isfinite(p)) else [float(c) for c in p]
        for name, val in self.scalars.items():
            out[name] = clean(float(val[i]))
        for name, val in self.contours.items():
            out[f"contour_{name}"] = clean(float(val[i]))
        for name, segs in self.segments.items():
            s = segs[i]
            keep = np.all(np.isfinite(s.reshape(s.shape[0], -1)), axis=1)
            out[f"segments_{name}"] = [[[float(c) for c in p] for p in seg] for seg in s[keep]]
        for name, flags in self.events.items():
            if bool(flags[i]):
                out.setdefault("events", [])
                events = out["events"]
                assert isinstance(events, list)
                events.append(name)
        return out
