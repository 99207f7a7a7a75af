"""Colours and sizes of the drawing, in one place.

The colours of what a controller reports are its channels' (declared on its spec,
:mod:`sandbox.core.controllers.channels`, from :mod:`sandbox.core.palette`), not listed here.

Sizes scale with what is shown: :class:`Scale` derives marker sizes, extrusion
heights, label and gizmo sizes from a span, which should be the largest side of the
part of the world the camera shows (:func:`sandbox.report.framing.shown_span`, or
:meth:`Scale.shown`), not of the scene bounds: a Ch. 6 scene is 17 km long but
opens on a formation 400 m wide, and sizes taken from the bounds (a 1-km target
gizmo, 300-m labels) would cover it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sandbox.core.palette import BASIN_COLORS, RGB
from sandbox.core.types import Array

__all__ = [
    "BASIN_COLORS",
    "COLORS",
    "ROBOT_COLORS",
    "Scale",
    "level_colors",
    "tint",
]

COLORS: dict[str, RGB] = {
    "floor": (246, 247, 250),
    "grid_cell": (226, 229, 235),
    "grid_section": (200, 205, 214),
    "bounds": (120, 128, 140),
    "obstacle": (58, 66, 82),
    "obstacle_3d": (110, 122, 140),
    "region": (150, 110, 20),
    "goal": (22, 150, 70),
    "start": (120, 128, 140),
    "attractive": (60, 160, 90),
    "repulsive": (225, 105, 40),
    "highlight": (214, 0, 170),
    "selected": (0, 170, 220),
    "stationary_min": (200, 30, 30),
    "stationary_saddle": (250, 170, 0),
    "stationary_max": (120, 60, 200),
    "attraction": (40, 170, 90),
    "scale_bar": (30, 30, 30),
    "slice": (90, 150, 220),
}

ROBOT_COLORS: tuple[RGB, ...] = (
    (33, 102, 214),
    (0, 150, 136),
    (156, 39, 176),
    (230, 81, 0),
    (96, 125, 139),
    (194, 24, 91),
)

# Composite potential: low (near the goal) deep blue → violet → warm red (high).
_STOPS = np.array([[28, 78, 168], [112, 72, 170], [196, 70, 120], [226, 120, 60]], dtype=float)


def tint(color: RGB, amount: float) -> RGB:
    """``color`` mixed with white by ``amount`` (0: unchanged, 1: white)."""
    c = np.asarray(color, dtype=float)
    return tuple(int(v) for v in c + (255.0 - c) * amount)  # type: ignore[return-value]


def level_colors(potential: str, n: int) -> Array:
    """``(n, 3)`` uint8 colours for ``n`` increasing levels of ``potential``."""
    if n == 0:
        return np.zeros((0, 3), dtype=np.uint8)
    s = np.linspace(0.0, 1.0, n) if n > 1 else np.zeros(1)
    if potential == "composite":
        pos = s * (len(_STOPS) - 1)
        i = np.minimum(pos.astype(int), len(_STOPS) - 2)
        f = (pos - i)[:, None]
        out = _STOPS[i] * (1 - f) + _STOPS[i + 1] * f
    else:
        base = np.asarray(COLORS[potential], dtype=float)
        # Repulsive: darker near the obstacle (high levels); attractive: darker far.
        out = base[None, :] + (255.0 - base[None, :]) * (0.55 * (1.0 - s))[:, None]
    return np.clip(out, 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class Scale:
    """World-derived sizes (metres) for a scene whose largest side is ``span``."""

    span: float
    #: The smallest robot radius (m); telemetry markers are kept within a few of it
    #: so that a formation tens of metres wide in a kilometres-wide world stays legible.
    robot: float = float("inf")

    @classmethod
    def shown(cls, lo: Array, hi: Array, robot: float = float("inf")) -> Scale:
        """The sizes for a view showing the box ``lo``–``hi`` (its largest side)."""
        side = np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)
        return cls(float(np.max(side)), robot)

    @property
    def marker(self) -> float:
        return 0.012 * self.span

    @property
    def detail(self) -> float:
        """Size of the markers drawn at robots' scale (telemetry points)."""
        return min(self.marker, 3.0 * self.robot) if self.robot > 0 else self.marker

    @property
    def height(self) -> float:
        """Extrusion height of 2-D obstacles."""
        return 0.012 * self.span

    @property
    def label_em(self) -> float:
        """World size of a label's em at font scale 1 when the bounds fill the view."""
        return 0.018 * self.span

    @property
    def lift(self) -> float:
        """Height unit of what is drawn above a 2-D floor at robots' scale (robots,
        targets, trails, telemetry): ``height``, or less when the robots are tiny."""
        return min(self.height, 2.0 * self.detail)

    @property
    def gizmo(self) -> float:
        return 0.06 * self.span

    @property
    def line(self) -> float:
        """Screen-space line width (px) of level curves."""
        return 1.4

    def grid_cell(self) -> float:
        """A round grid cell size giving about 20 to 50 cells across."""
        raw = self.span / 30.0
        mag = 10.0 ** np.floor(np.log10(raw))
        for m in (1.0, 2.0, 5.0, 10.0):
            if m * mag >= raw:
                return float(m * mag)
        return float(10 * mag)
