"""A run drawn as a small SVG picture (pure Python: no browser, no GPU).

Seen from above, framed as the browser frames the scene when it opens
(:func:`sandbox.report.framing.scene_frame`: the scenario's ``view``, else the robots,
obstacles and targets' paths with a margin; the picture's aspect ratio kept within
:data:`ASPECTS`): the floor and the scene bounds, level curves of the composite
potential ``P = Pa + Pr`` ((2.1.3) + (2.1.5)) of the first robot's field in 2-D
(the level sets of :mod:`sandbox.report.field_grid`, in the colours of the live UI),
the obstacles at ``t = 0`` (a moving one also with its path, dashed), the targets
(a moving one with its path), each robot's start ring, trail and final position.
3-D scenes are projected on the x–y plane (spheres as discs, boxes as rectangles;
no level curves).
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape

import numpy as np
import shapely

from sandbox.core.geometry import Box, Shape, Sphere
from sandbox.report.field_grid import choose_levels, compute_field, level_sets
from sandbox.report.framing import Frame, scene_frame
from sandbox.report.style import COLORS, ROBOT_COLORS, level_colors, tint
from sandbox.scenario.viewport import View
from sandbox.sim.batch import field_for_robot
from sandbox.sim.engine import Setup

__all__ = ["ASPECTS", "thumbnail_frame", "thumbnail_svg"]

RGB = tuple[int, int, int]
#: The narrowest and widest picture (width / height); a ``view`` (its width alone
#: fixed) gets 4:3, the gallery card's shape.
ASPECTS = (0.75, 2.0)
VIEW_ASPECT = 4.0 / 3.0
#: Radius (px) of the start rings and final-position dots, at least.
ROBOT_PX = 3.5


def _rgb(c: Sequence[int] | np.ndarray) -> str:
    return "#{:02x}{:02x}{:02x}".format(*(int(v) for v in c[:3]))


def _chains(segments: np.ndarray) -> list[np.ndarray]:
    """Segments ``(S, 2, 2)`` joined into polylines where one ends where the next starts."""
    out: list[np.ndarray] = []
    start = 0
    for i in range(1, len(segments) + 1):
        if i == len(segments) or not np.allclose(segments[i, 0], segments[i - 1, 1]):
            run = segments[start:i]
            out.append(np.vstack([run[:, 0], run[-1:, 1]]))
            start = i
    return out


class _Canvas:
    """World → pixel mapping (y up) and the SVG elements drawn so far."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, width: int) -> None:
        self.lo, self.hi = np.asarray(lo, dtype=float)[:2], np.asarray(hi, dtype=float)[:2]
        span = self.hi - self.lo
        self.k = width / float(span[0])
        self.width, self.height = width, max(1, round(float(span[1]) * self.k))
        self.parts: list[str] = []

    def xy(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=float)[..., :2]
        return np.stack([(p[..., 0] - self.lo[0]) * self.k, (self.hi[1] - p[..., 1]) * self.k], -1)

    def d(self, points: np.ndarray, closed: bool = False) -> str:
        px = self.xy(points)
        body = " L".join(f"{x:.1f} {y:.1f}" for x, y in px)
        return f"M{body}{' Z' if closed else ''}"

    def path(self, d: str, **attrs: object) -> None:
        extra = " ".join(f'{k.replace("_", "-")}="{v}"' for k, v in attrs.items())
        self.parts.append(f'<path d="{d}" {extra}/>')

    def circle(self, c: np.ndarray, r_px: float, **attrs: object) -> None:
        x, y = self.xy(c)
        extra = " ".join(f'{k.replace("_", "-")}="{v}"' for k, v in attrs.items())
        self.parts.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r_px:.1f}" {extra}/>')


def _shape_path(canvas: _Canvas, shape: Shape) -> str:
    if isinstance(shape, Sphere):
        c, r = np.asarray(shape.center, dtype=float), float(shape.radius)
        a = np.linspace(0, 2 * np.pi, 33)[:-1]
        return canvas.d(c[:2] + r * np.column_stack([np.cos(a), np.sin(a)]), closed=True)
    if isinstance(shape, Box):
        lo, hi = (np.asarray(b, dtype=float) for b in shape.bounds())
        ring = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        return canvas.d(ring, closed=True)
    geom = shapely.simplify(shape.to_shapely(), 0.5 / canvas.k)
    rings = [
        np.asarray(ring.coords, dtype=float)
        for part in shapely.get_parts(geom)
        for ring in shapely.get_rings(part)
    ]
    return " ".join(canvas.d(r[:-1], closed=True) for r in rings if len(r) > 2)


def _field(canvas: _Canvas, setup: Setup) -> None:
    """A few composite level curves of the first robot's field (2-D)."""
    field, _ = field_for_robot(setup, setup.robots[0], 0.0)
    grid = compute_field(field, resolution=90)
    levels = choose_levels(grid, "composite", count=10)
    levels, per_level = level_sets(grid, "composite", levels, tolerance=1.5 / canvas.k)
    colors = level_colors("composite", len(levels))
    for segs, color in zip(per_level, colors, strict=True):
        if len(segs):
            d = " ".join(canvas.d(ch) for ch in _chains(segs))
            canvas.path(d, fill="none", stroke=_rgb(color), stroke_width="0.8", opacity="0.7")


def _decimate(points: np.ndarray, tolerance: float) -> np.ndarray:
    if len(points) < 3:
        return points
    line = shapely.simplify(shapely.linestrings(points[:, :2]), tolerance)
    return np.asarray(line.coords, dtype=float)


def thumbnail_frame(
    setup: Setup, view: View | None = None
) -> tuple[Frame, tuple[np.ndarray, np.ndarray]]:
    """The frame of the picture and the x–y rectangle it shows (m)."""
    frame = scene_frame(setup, view)
    w, h = float(frame.size[0]), float(frame.size[1])
    aspect = VIEW_ASPECT if h <= 0 else float(np.clip(w / h, *ASPECTS))
    return frame, frame.shown(aspect)


def thumbnail_svg(
    setup: Setup, trails: Sequence[np.ndarray], *, width: int = 320, view: View | None = None
) -> str:
    """The picture of a run of ``setup`` whose robots went along ``trails`` (``(n, dim)``),
    framed on the scenario's ``view`` if given (:func:`thumbnail_frame`)."""
    world = setup.world
    _, (lo, hi) = thumbnail_frame(setup, view)
    cv = _Canvas(lo, hi, width)
    b_lo, b_hi = (np.asarray(b, dtype=float) for b in world.bounds)
    floor = np.array(
        [[b_lo[0], b_lo[1]], [b_hi[0], b_lo[1]], [b_hi[0], b_hi[1]], [b_lo[0], b_hi[1]]]
    )
    cv.path(cv.d(floor, closed=True), fill=_rgb(COLORS["floor"]), stroke=_rgb(COLORS["bounds"]))
    if world.dim == 2 and setup.robots:
        _field(cv, setup)
    ts = np.linspace(0.0, float(setup.config.duration), 120)
    color = COLORS["obstacle"] if world.dim == 2 else COLORS["obstacle_3d"]
    for o in world.obstacles:
        if not o.motion.is_static:
            ref = np.asarray(o.shape.reference, dtype=float)
            track = np.array([o.motion.at(float(t), ref).position for t in ts])
            cv.path(cv.d(track), fill="none", stroke=_rgb(color), stroke_dasharray="3 2")
        cv.path(_shape_path(cv, o.shape), fill=_rgb(color), fill_opacity="0.85")
    goal = _rgb(COLORS["goal"])
    for target in world.targets.values():
        if not target.motion.is_static:
            track = np.array([target.at(float(t)).position for t in ts])
            cv.path(cv.d(track), fill="none", stroke=goal, stroke_dasharray="4 2")
        end = target.at(float(setup.config.duration)).position
        cv.circle(end, 5.0, fill="none", stroke=goal, stroke_width="2")
        cv.circle(end, 2.0, fill=goal)
    for i, robot in enumerate(setup.robots):
        c = ROBOT_COLORS[i % len(ROBOT_COLORS)]
        r_px = max(ROBOT_PX, float(robot.model_params.radius) * cv.k)
        cv.circle(robot.x0[: world.dim], r_px, fill="none", stroke=_rgb(tint(c, 0.3)))
        trail = np.asarray(trails[i] if i < len(trails) else np.zeros((0, 2)), dtype=float)
        if len(trail) >= 2:
            pts = _decimate(trail, 0.6 / cv.k)
            cv.path(cv.d(pts), fill="none", stroke=_rgb(c), stroke_width="1.8")
        if len(trail):
            cv.circle(trail[-1], r_px, fill=_rgb(c), stroke="#ffffff", stroke_width="1")
    title = escape(setup.name)
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{cv.width}" height="{cv.height}" '
        f'viewBox="0 0 {cv.width} {cv.height}" role="img" aria-label="{title}">'
        f"<title>{title}</title>" + "".join(cv.parts) + "</svg>\n"
    )
