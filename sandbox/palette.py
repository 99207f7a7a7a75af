"""Colours shared by the command line's images and the browser.

A leaf module (no imports from the package): ``sandbox.cli_basin`` and
``sandbox.ui.style`` both read it, so a basin map looks the same in a PNG and in
the scene.
"""

from __future__ import annotations

__all__ = ["BASIN_COLORS", "RGB"]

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
