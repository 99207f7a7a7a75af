"""What a controller's telemetry carries, and what the browser may draw from it.

A controller's spec (:class:`~sandbox.core.controllers.registry.ControllerSpec`)
declares

- its **channels**: every key of its :class:`~sandbox.core.types.Telemetry`
  (``points``, ``scalars``, ``rings``, ``segments``, ``contours``, ``events``) with a
  label, a colour of :mod:`sandbox.core.palette` and a unit;
- its **overlays**: what the browser may draw from those channels or from its
  gains (:data:`Overlay`).  The UI renders every overlay kind generically, so a new
  controller's markers show with no UI edit.

Plain data: nothing here draws (no viser in ``core``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from sandbox.core.palette import RGB, pick
from sandbox.core.types import Array, Telemetry

__all__ = [
    "Channel",
    "ChannelKind",
    "CircleAbout",
    "ClearanceRings",
    "LevelCurve",
    "Links",
    "Marker",
    "Overlay",
    "Ring",
    "event",
    "hysteresis_band",
    "point",
    "scalar",
]

ChannelKind = Literal["point", "scalar", "ring", "segments", "contour", "event"]


@dataclass(frozen=True)
class Channel:
    """One named entry of a controller's telemetry.

    Attributes:
        name: the key in the telemetry's table of ``kind`` (``"planned_goal"``).
        kind: which table: ``point`` (``(N, dim)``), ``scalar`` (``(N,)``), ``ring``
            (``(N,)`` radii), ``segments`` (``(N, K, 2, dim)``), ``contour`` (``(N,)``
            levels of the potential ``name``), ``event`` (``(N,)`` bools).
        label: a human name with the thesis's symbol (``"planned goal qp"``).
        color: its colour (:mod:`sandbox.core.palette`); ``None`` picks a stable one.
        unit: the unit of its values (``"m"``, ``"rad"``; ``""`` for none).
    """

    name: str
    kind: ChannelKind
    label: str
    color: RGB | None = None
    unit: str = ""

    @property
    def rgb(self) -> RGB:
        return self.color if self.color is not None else pick(self.name)

    def table(self, telemetry: Telemetry) -> Mapping[str, npt.NDArray[Any]]:
        """The telemetry's table this channel lives in."""
        tables: dict[str, Mapping[str, npt.NDArray[Any]]] = {
            "point": telemetry.points,
            "scalar": telemetry.scalars,
            "ring": telemetry.rings,
            "segments": telemetry.segments,
            "contour": telemetry.contours,
            "event": telemetry.events,
        }
        return tables[self.kind]

    def value(self, telemetry: Telemetry, k: int) -> Array | None:
        """Robot row ``k``'s value as a float array, or ``None`` when not reported."""
        table = self.table(telemetry)
        if self.name not in table:
            return None
        return np.asarray(table[self.name][k], dtype=float)


def point(name: str, label: str, color: RGB | None = None) -> Channel:
    """A point channel (metres)."""
    return Channel(name, "point", label, color, "m")


def scalar(name: str, label: str, unit: str = "") -> Channel:
    """A scalar channel."""
    return Channel(name, "scalar", label, None, unit)


def event(name: str, label: str) -> Channel:
    """An event channel."""
    return Channel(name, "event", label)


@dataclass(frozen=True)
class Marker:
    """A labelled dot at point channel ``point``, hidden while it is NaN."""

    point: str


@dataclass(frozen=True)
class CircleAbout:
    """A circle of the radius ring channel ``radius`` reports about point ``center``
    (e.g. the virtual circle of radius ``Ds`` about ``qd``, (3.2.12))."""

    center: str
    radius: str


@dataclass(frozen=True)
class Links:
    """The line segments of segments channel ``segments`` (e.g. the links of S(t))."""

    segments: str


@dataclass(frozen=True)
class LevelCurve:
    """The level curve of the potential contour channel ``contour`` names, at the
    level it reports: the component nearest point channel ``anchor`` (the level set
    of ``Pr`` the planned goal slides along in stage B, (2.3.3))."""

    contour: str
    anchor: str


@dataclass(frozen=True)
class Ring:
    """One ring of :class:`ClearanceRings`: the robot's clearance ``clearance`` (m)."""

    clearance: float
    label: str
    dashed: bool = False


@dataclass(frozen=True)
class ClearanceRings:
    """Rings about every obstacle where the robot's clearance is ``rings(params)``.

    Drawn for the selected robot (its radius is added to each clearance, as the
    controllers measure clearance from the robot's centre minus its radius); they
    follow moving obstacles.  E.g. the boundary of a switch and its hysteresis band.
    """

    label: str
    rings: Callable[[Any], tuple[Ring, ...]]
    color: RGB


Overlay = Marker | CircleAbout | Links | LevelCurve | ClearanceRings


def hysteresis_band(label: str, boundary: str, color: RGB) -> ClearanceRings:
    """The rings of a switch at the clearance gain ``boundary`` (``"D"``, ``"Do"``) with
    the hysteresis gain ``hysteresis`` = h: entry at ``boundary`` (solid), exit at
    ``boundary + h`` (dashed); one ring when ``h = 0`` (the thesis's literal rule)."""

    def rings(params: Any) -> tuple[Ring, ...]:
        at, h = float(getattr(params, boundary)), float(params.hysteresis)
        entry = Ring(at, f"switch at clearance {boundary}")
        if h <= 0.0:
            return (entry,)
        return entry, Ring(at + h, f"switch back at clearance {boundary} + h", dashed=True)

    return ClearanceRings(label, rings, color)
