"""Colours shared by the command line's images, the controllers' specs and the browser.

A leaf module (no imports from the package): ``sandbox.cli.basin``,
``sandbox.report.style`` and the controller specs (the colours of their telemetry
channels, :mod:`sandbox.core.controllers.channels`) all read it, so a basin map looks the
same in a PNG and in the scene and a channel has one colour everywhere.
"""

from __future__ import annotations

__all__ = [
    "AMBER",
    "BASIN_COLORS",
    "BROWN",
    "EXTRA",
    "GREY",
    "INK",
    "LIME",
    "RGB",
    "ROSE",
    "SKY",
    "TEAL",
    "VIOLET",
    "pick",
]

RGB = tuple[int, int, int]

#: RGB per basin label (the labels of :data:`sandbox.sim.batch.LABELS`).
BASIN_COLORS: dict[str, RGB] = {
    "reached": (46, 160, 67),
    "trapped": (214, 39, 40),
    "stalled": (255, 127, 14),
    "collided": (148, 103, 189),
    "timeout": (31, 119, 180),
    "blocked": (60, 60, 60),
}

# Named colours for what the controllers report (their specs choose among them).
AMBER: RGB = (245, 124, 0)
INK: RGB = (20, 20, 20)
VIOLET: RGB = (142, 36, 170)
TEAL: RGB = (0, 137, 123)
GREY: RGB = (90, 90, 90)
SKY: RGB = (3, 155, 229)
LIME: RGB = (124, 179, 66)
ROSE: RGB = (216, 27, 96)
BROWN: RGB = (109, 76, 65)
#: For a channel that names no colour: one of these, picked by its name (:func:`pick`).
EXTRA: tuple[RGB, ...] = (SKY, LIME, ROSE, BROWN)


def pick(name: str) -> RGB:
    """A stable colour of :data:`EXTRA` for ``name``."""
    return EXTRA[sum(map(ord, name)) % len(EXTRA)]
