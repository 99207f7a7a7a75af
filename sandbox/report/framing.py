"""Where the camera looks: the extent of a scene over its run, and its framing.

Shared by the live tab (:func:`sandbox.ui.tab.frame_camera`) and the recorded
replays (:mod:`sandbox.ui.replay`), so both frame a scene alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sandbox.sim.engine import Setup

__all__ = ["CameraPose", "camera_pose", "world_extent"]


def world_extent(setup: Setup, samples: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """The scene bounds grown to cover every obstacle and target over the motion."""
    world = setup.world
    lo, hi = (np.asarray(b, dtype=float).copy() for b in world.bounds)
    ts = np.linspace(0.0, float(setup.config.duration), samples)
    for o in world.obstacles:
        s_lo, s_hi = (np.asarray(b, dtype=float) for b in o.shape.bounds())
        ref = np.asarray(o.shape.reference, dtype=float)
        for t in ts if not o.motion.is_static else ts[:1]:
            p = np.asarray(o.motion.at(float(t), ref).position, dtype=float)
            lo, hi = np.minimum(lo, s_lo - ref + p), np.maximum(hi, s_hi - ref + p)
    for g in world.targets.values():
        for t in ts if not g.motion.is_static else ts[:1]:
            p = np.asarray(g.at(float(t)).position, dtype=float)
            lo, hi = np.minimum(lo, p), np.maximum(hi, p)
    for r in setup.robots:
        p = np.asarray(r.x0[: world.dim], dtype=float)
        lo, hi = np.minimum(lo, p), np.maximum(hi, p)
    return lo, hi


@dataclass(frozen=True)
class CameraPose:
    """A camera framing: vertical field of view (rad), pose and clipping planes."""

    fov: float
    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    near: float
    far: float


def camera_pose(bounds: tuple[np.ndarray, np.ndarray], aspect: float = 1.4) -> CameraPose:
    """The framing of ``bounds``: top-down and narrow in 2-D, an orbit view in 3-D."""
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    if lo.shape[0] == 2:
        center = np.array([*(lo + hi) / 2.0, 0.0])
        size = hi - lo
        fov = np.deg2rad(12.0)
        dist = max(size[1] * 1.14, size[0] * 1.14 / aspect) / (2.0 * np.tan(fov / 2.0))
        position = center + np.array([0.0, -1e-3 * dist, dist])
        near, far = dist * 0.02, dist * 20.0
    else:
        center = (lo + hi) / 2.0
        span = float(np.max(hi - lo))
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
