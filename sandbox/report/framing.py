"""Where the camera looks: the part of a scene shown when it opens, and its camera pose.

Shared by the live tab (:func:`sandbox.ui.tab.frame_camera`), the recorded replays
(:mod:`sandbox.ui.replay`) and the gallery thumbnails (:mod:`sandbox.export.thumbnail`),
so that all three frame a scene alike.

What is shown first (:func:`scene_frame`):

- the scenario's ``view`` when it has one (:class:`~sandbox.scenario.View`): ``width``
  metres across, centred on ``center``;
- else *what matters*: every robot's start, every obstacle (where it is at
  ``t = 0``) and every target over the run (a moving one's whole path: what its
  robots follow), with a margin (:data:`FIT`), not the whole bounds;
- unless that is so wide that the robots are lost in it, drawn under about 2 px
  (:data:`LOST_DIAMETERS`; a formation of 2-m robots in a 17-km world, Ch. 6): then
  the robots' starts, their sensor ranges and their targets at ``t = 0``, or, if
  that still draws a robot under about 8 px (:data:`MAX_ROBOT_DIAMETERS`), the
  starts and sensor ranges alone.

The sizes of what is drawn (:class:`~sandbox.report.style.Scale`) are meant to follow
the frame's span (:func:`shown_span`), not the bounds'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sandbox.scenario.viewport import View
from sandbox.sim.engine import Setup

__all__ = [
    "ASPECT",
    "FIT",
    "LOST_DIAMETERS",
    "MAX_ROBOT_DIAMETERS",
    "CameraPose",
    "Frame",
    "camera_pose",
    "focus_extent",
    "run_extent",
    "scene_frame",
    "shown_span",
    "world_extent",
]

#: The fit of a box in the picture (:func:`camera_pose`): the box's sides times this,
#: a margin of 7 % on every side.
FIT = 1.14
#: An automatic frame wider than this many diameters of the smallest robot loses the
#: robots (under 2 px on a canvas ≈ 1,050 px wide: 1,400 px less the panel) ...
LOST_DIAMETERS = 500.0
#: ... and is then narrowed on them, to at most this many: 8 px a robot.
MAX_ROBOT_DIAMETERS = 130.0
#: Aspect ratio (width / height) the frames are judged at when the canvas is not known.
ASPECT = 1.4


@dataclass(frozen=True)
class Frame:
    """A part of the world to show: ``center`` (``dim`` numbers) and the sides
    ``size`` to fit in the picture (m, margin included).

    A zero side is free: a scenario's ``view`` fixes the width only, the height
    follows from the picture's aspect ratio.
    """

    center: tuple[float, ...]
    size: tuple[float, ...]

    @property
    def lo(self) -> np.ndarray:
        return np.asarray(self.center, dtype=float) - np.asarray(self.size, dtype=float) / 2.0

    @property
    def hi(self) -> np.ndarray:
        return np.asarray(self.center, dtype=float) + np.asarray(self.size, dtype=float) / 2.0

    def shown(self, aspect: float) -> tuple[np.ndarray, np.ndarray]:
        """The x–y rectangle a picture of ``aspect`` (width / height) shows of it."""
        w, h = float(self.size[0]), float(self.size[1])
        w = max(w, h * aspect)
        half = np.array([w, w / aspect]) / 2.0
        c = np.asarray(self.center[:2], dtype=float)
        return c - half, c + half


def _robot_boxes(setup: Setup, reach: str) -> tuple[np.ndarray, np.ndarray]:
    """Each robot's start grown by its radius (``reach="radius"``) or sensor range."""
    dim = setup.world.dim
    starts = np.array([r.x0[:dim] for r in setup.robots], dtype=float).reshape(-1, dim)
    grow = np.array(
        [float(getattr(r.model_params, reach)) for r in setup.robots], dtype=float
    ).reshape(-1, 1)
    return starts - grow, starts + grow


def _grow(
    lo: np.ndarray, hi: np.ndarray, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The box ``lo``–``hi`` grown to cover the boxes ``a``–``b`` (rows)."""
    if len(a) == 0:
        return lo, hi
    return np.minimum(lo, a.min(axis=0)), np.maximum(hi, b.max(axis=0))


def _targets(setup: Setup, ts: np.ndarray) -> np.ndarray:
    """Every target's positions at the times ``ts`` (a static one: once), as rows."""
    points = [
        np.asarray(g.at(float(t)).position, dtype=float)
        for g in setup.world.targets.values()
        for t in (ts if not g.motion.is_static else ts[:1])
    ]
    return np.array(points, dtype=float).reshape(-1, setup.world.dim)


def _obstacles(setup: Setup, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every obstacle's bounding box at the times ``ts`` (a static one: once), as rows."""
    lows, highs = [], []
    for o in setup.world.obstacles:
        s_lo, s_hi = (np.asarray(b, dtype=float) for b in o.shape.bounds())
        ref = np.asarray(o.shape.reference, dtype=float)
        for t in ts if not o.motion.is_static else ts[:1]:
            p = np.asarray(o.motion.at(float(t), ref).position, dtype=float)
            lows.append(s_lo - ref + p)
            highs.append(s_hi - ref + p)
    dim = setup.world.dim
    return np.array(lows).reshape(-1, dim), np.array(highs).reshape(-1, dim)


def run_extent(setup: Setup, samples: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """The scene bounds grown to cover every obstacle, target and robot start over the run."""
    ts = np.linspace(0.0, float(setup.config.duration), samples)
    lo, hi = (np.asarray(b, dtype=float).copy() for b in setup.world.bounds)
    lo, hi = _grow(lo, hi, *_robot_boxes(setup, "radius"))
    lo, hi = _grow(lo, hi, *_obstacles(setup, ts))
    points = _targets(setup, ts)
    return _grow(lo, hi, points, points)


def focus_extent(setup: Setup, samples: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """The box of what matters when the scene opens, no margin: the robots' starts (with
    their radii), the obstacles where they are at ``t = 0`` and the targets over the run
    (a moving target's path is what its robots follow).  An empty scene: its bounds."""
    dim = setup.world.dim
    ts = np.linspace(0.0, float(setup.config.duration), samples)
    lo, hi = np.full(dim, np.inf), np.full(dim, -np.inf)
    lo, hi = _grow(lo, hi, *_robot_boxes(setup, "radius"))
    lo, hi = _grow(lo, hi, *_obstacles(setup, ts[:1]))
    points = _targets(setup, ts)
    lo, hi = _grow(lo, hi, points, points)
    if not np.all(lo <= hi):
        b_lo, b_hi = (np.asarray(b, dtype=float).copy() for b in setup.world.bounds)
        return b_lo, b_hi
    return lo, hi


def _legible(
    setup: Setup, lo: np.ndarray, hi: np.ndarray, diameters: float = MAX_ROBOT_DIAMETERS
) -> bool:
    """Whether every robot of radius > 0 spans ``1 / diameters`` of the frame's width."""
    radii = [float(r.model_params.radius) for r in setup.robots]
    radii = [r for r in radii if r > 0]
    if not radii:
        return True
    side = hi - lo
    width = max(float(side[0]), float(side[1]) * ASPECT) * FIT
    return width <= diameters * 2.0 * min(radii)


def _padded(setup: Setup, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``lo``–``hi`` grown by a robot radius on every side (never a degenerate side)."""
    radii = [float(r.model_params.radius) for r in setup.robots]
    b_lo, b_hi = (np.asarray(b, dtype=float) for b in setup.world.bounds)
    pad = max(max(radii, default=0.0), 1e-3 * float(np.max(b_hi - b_lo)))
    return lo - pad, hi + pad


def world_extent(
    setup: Setup, samples: int = 200, *, view: View | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The box the camera fits when the scene opens (:func:`camera_pose` adds its
    margin): what matters (see the module docstring), or ``view``'s (zero height: its
    width alone is fitted, to ``view.width`` with the margin)."""
    dim = setup.world.dim
    if view is not None:
        center = np.asarray(view.center[:dim], dtype=float)
        half = np.zeros(dim)
        half[0] = float(view.width) / FIT / 2.0
        return center - half, center + half
    lo, hi = focus_extent(setup, samples)
    if setup.robots and not _legible(setup, lo, hi, LOST_DIAMETERS):
        s_lo, s_hi = _robot_boxes(setup, "sensor_range")
        team = s_lo.min(axis=0), s_hi.max(axis=0)
        t0 = _targets(setup, np.zeros(1))
        lo, hi = _grow(*team, t0, t0)
        if not _legible(setup, lo, hi):
            lo, hi = team
    return _padded(setup, lo, hi)


def scene_frame(setup: Setup, view: View | None = None, samples: int = 200) -> Frame:
    """What is shown when the scene opens, margin included (see the module docstring)."""
    if view is not None:
        dim = setup.world.dim
        center = tuple(float(v) for v in view.center[:dim])
        return Frame(center, (float(view.width),) + (0.0,) * (dim - 1))
    return _box_frame(world_extent(setup, samples))


def shown_span(setup: Setup, view: View | None = None, aspect: float = ASPECT) -> float:
    """The largest side of what the camera shows first (on a picture of ``aspect``):
    the span :class:`~sandbox.report.style.Scale` sizes should follow."""
    lo, hi = scene_frame(setup, view).shown(aspect)
    return float(np.max(hi - lo))


@dataclass(frozen=True)
class CameraPose:
    """A camera framing: vertical field of view (rad), pose and clipping planes."""

    fov: float
    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    near: float
    far: float


def camera_pose(
    bounds: tuple[np.ndarray, np.ndarray] | Frame, aspect: float = ASPECT
) -> CameraPose:
    """The framing of ``bounds``: a box (with :data:`FIT`'s margin) or a :class:`Frame`
    (as it is); top-down and narrow in 2-D, an orbit view in 3-D."""
    frame = bounds if isinstance(bounds, Frame) else _box_frame(bounds)
    center = np.asarray(frame.center, dtype=float)
    size = np.asarray(frame.size, dtype=float)
    if center.shape[0] == 2:
        center = np.array([*center, 0.0])
        fov = np.deg2rad(12.0)
        fit = max(size[1], size[0] / aspect, 1e-9)
        dist = fit / (2.0 * np.tan(fov / 2.0))
        position = center + np.array([0.0, -1e-3 * dist, dist])
        near, far = dist * 0.02, dist * 20.0
    else:
        span = max(float(np.max(size)), 1e-9)
        fov = np.deg2rad(50.0)
        position = center + span * np.array([1.1, -1.5, 0.9])
        near, far = span * 0.01, span * 20.0
    return CameraPose(
        float(fov),
        (float(position[0]), float(position[1]), float(position[2])),
        (float(center[0]), float(center[1]), float(center[2])),
        float(near),
        float(far),
    )


def _box_frame(bounds: tuple[np.ndarray, np.ndarray]) -> Frame:
    """The frame of a box: its sides times :data:`FIT`."""
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    center, size = (lo + hi) / 2.0, (hi - lo) * FIT
    return Frame(tuple(float(v) for v in center), tuple(float(v) for v in size))
