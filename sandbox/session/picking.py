"""Where a click in the scene lands, and what it selects or places (split from the document).

:func:`click_point` meets the pointer's ray with the floor (2-D) or the scene's
mid-height plane (3-D), :func:`scene_point` keeps it only inside the bounds;
:func:`pick` finds the object under that point: a robot's start or a target marker
within 2 % of the scene, else the obstacle it is in; :func:`placed` is the document
with what an armed click adds there.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from sandbox.session import authoring as a
from sandbox.session.authoring import ItemKind
from sandbox.sim.engine import Setup

__all__ = ["click_point", "pick", "placed", "scene_point"]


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


def scene_point(
    setup: Setup, origin: tuple[float, ...], direction: tuple[float, ...]
) -> np.ndarray | None:
    """Where a click's ray meets the scene's floor (2-D) or mid-height plane (3-D),
    or ``None`` when it misses it or lands outside the bounds."""
    world = setup.world
    lo, hi = (np.asarray(b, dtype=float) for b in world.bounds)
    z = 0.0 if world.dim == 2 else float(lo[2] + hi[2]) / 2.0
    p = click_point(origin, direction, world.dim, z)
    if p is None or np.any(p < lo) or np.any(p > hi):
        return None
    return p


def placed(
    doc: Mapping[str, Any], what: str, p: np.ndarray, selected: tuple[ItemKind, int] | None
) -> tuple[a.Doc, ItemKind]:
    """The document with a ``what`` (a shape, ``robot`` or ``target``) added at ``p``, and
    the list it went to; a robot copies the selected one, if a robot is selected."""
    if what == "robot":
        like = selected[1] if selected and selected[0] == "robots" else None
        return a.add_robot(doc, p, like), "robots"
    if what == "target":
        return a.add_target(doc, p), "targets"
    return a.add_obstacle(doc, what, p), "obstacles"
