"""Where a click in the scene lands, and what it selects (split from the document).

:func:`click_point` meets the pointer's ray with the floor (2-D) or the scene's
mid-height plane (3-D); :func:`pick` finds the object under that point: a robot's
start or a target marker within 2 % of the scene, else the obstacle it is in.
"""

from __future__ import annotations

import numpy as np

from sandbox.session.authoring import ItemKind
from sandbox.sim.engine import Setup

__all__ = ["click_point", "pick"]


def click_point(
    origin: tuple[float, ...], direction: tuple[float, ...], dim: int, z: float
) -> np.ndarray | None:
    """Where a click's ray meets the plane at height ``z`` (2-D: the floor, ``z = 0``);
    ``None`` when it runs parallel to it or away from it."""
    o, d = np.asarray(origin, dtype=float), np.asarray(direction, dtype=float)
    if abs(d[2]) < 1e-9:
        return None
    s = (z - o[2]) / d[2]
    if s <= 0 or not np.isfinite(s):
        return None
    p = o + s * d
    return p[:2] if dim == 2 else p


def pick(setup: Setup, t: float, p: np.ndarray) -> tuple[ItemKind, int] | None:
    """What a click at ``p`` selects at time ``t``: a robot's start or target marker,
    else an obstacle (``None``: nothing)."""
    span = float(np.max(np.asarray(setup.world.bounds[1]) - np.asarray(setup.world.bounds[0])))
    reach = 0.02 * span
    best: tuple[float, ItemKind, int] | None = None
    for i, r in enumerate(setup.robots):
        d = float(np.linalg.norm(r.x0[: setup.world.dim] - p)) - r.model_params.radius
        if d <= reach and (best is None or d < best[0]):
            best = (d, "robots", i)
    for i, target in enumerate(setup.world.targets.values()):
        d = float(np.linalg.norm(target.at(t).position - p))
        if d <= reach and (best is None or d < best[0]):
            best = (d, "targets", i)
    if best is None:
        shapes, _, _ = setup.world.shapes_at(t)
        for i, shape in enumerate(shapes):
            d = float(np.asarray(shape.distance(p[None, :]).value).reshape(-1)[0])
            if d <= 0 and (best is None or d < best[0]):
                best = (d, "obstacles", i)
    return None if best is None else (best[1], best[2])
