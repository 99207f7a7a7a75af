"""The plain-numpy reference loop the benchmark compares the engine with.

What a person would write for one scene, with no engine around it: the standard
law (2.1.6) ``u1 = −2k1(q − qg) − Σ kr(1/D − 1/d)∇d − ξv`` for a batch of double
integrators among circles and polygons, integrated exactly under a zero-order
hold and projected onto the speed bound, with a collision check and the running
minimum clearance every step.  Circles are one array of centres and radii;
polygons one array of padded edge tables.  No trace, no telemetry, no events.

:func:`reference_setup_arrays` reads a :class:`~sandbox.sim.engine.Setup` whose
robots all run ``pfm`` on double integrators; :func:`run_reference` steps it and
returns the positions, so the benchmark can show that both produce the same path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sandbox.core.types import Array
from sandbox.sim.engine import Setup

__all__ = ["ReferenceScene", "reference_scene", "run_reference"]


@dataclass(frozen=True)
class ReferenceScene:
    """The arrays the reference loop needs."""

    q0: Array
    v0: Array
    goal: Array
    centres: Array
    radii: Array
    seg: Array  # (7, P, W): ax, ay, dx, dy, 1/|d|², nx, ny; padding repeats edge 0
    valid: Array  # (P, W)
    k1: float
    k2: float
    D: float
    xi: float
    R: float
    vmax: float
    dt: float


def reference_scene(setup: Setup) -> ReferenceScene:
    """The reference loop's arrays for ``setup`` (pfm, double integrators, 2-D)."""
    from sandbox.core.geometry import Circle, Polygon, Rectangle

    robots = setup.robots
    first = robots[0]
    for r in robots:
        if r.controller.kind != "pfm" or r.model.kind != "double_integrator":
            raise ValueError("the reference loop runs pfm on double integrators only")
    gains = first.controller_params
    dim = setup.world.dim
    q0 = np.stack([r.x0[:dim] for r in robots])
    v0 = np.stack([r.x0[dim:] for r in robots])
    goal = setup.world.targets_at(0.0, tuple(r.target for r in robots))[0]
    circles = [o.shape for o in setup.world.obstacles if isinstance(o.shape, Circle)]
    rings = [o.shape for o in setup.world.obstacles if isinstance(o.shape, Polygon | Rectangle)]
    if len(circles) + len(rings) != len(setup.world.obstacles):
        raise ValueError("the reference loop knows circles, rectangles and polygons")
    width = max([s._seg.shape[1] for s in rings], default=1)
    seg = np.zeros((7, len(rings), width))
    valid = np.zeros((len(rings), width), dtype=bool)
    for p, s in enumerate(rings):
        n = s._seg.shape[1]
        seg[:, p, :n] = s._seg
        seg[:, p, n:] = s._seg[:, :1]
        valid[p, :n] = True
    vmax = first.model_params.limits.max_speed
    return ReferenceScene(
        q0, v0, goal,
        np.array([c.center for c in circles], dtype=float).reshape(-1, 2),
        np.array([c.radius for c in circles], dtype=float),
        seg, valid,
        float(gains.k1), float(gains.k2), float(gains.D), float(gains.xi),  # type: ignore[attr-defined]
        float(first.model_params.radius), float(np.inf if vmax is None else vmax),
        float(setup.config.dt),
    )  # fmt: skip


def run_reference(s: ReferenceScene, steps: int) -> tuple[Array, Array]:
    """Positions after ``steps`` steps and the minimum clearance, per robot."""
    q, v = s.q0.copy(), s.v0.copy()
    k1, k2, D, xi, R, vmax, dt = s.k1, s.k2, s.D, s.xi, s.R, s.vmax, s.dt
    ax, ay, dx, dy, il2, _, _ = s.seg
    slope = dx / np.where(dy != 0.0, dy, 1.0)
    by = ay + dy
    min_clear = np.full(q.shape[0], np.inf)
    for _ in range(steps):
        grad = 2.0 * k1 * (q - s.goal)
        clear = np.full(q.shape[0], np.inf)
        if s.radii.size:
            rel = q[:, None, :] - s.centres
            r = np.sqrt((rel * rel).sum(axis=2))
            d = r - s.radii - R
            w = np.where(d < D, k2 * (1.0 / D - 1.0 / np.maximum(d, 1e-9 * D)), 0.0) / r
            grad += (w[:, :, None] * rel).sum(axis=1)
            clear = d.min(axis=1)
        if ax.size:
            qx, qy = q[:, None, None, 0], q[:, None, None, 1]
            wx, wy = qx - ax, qy - ay
            t = np.clip((wx * dx + wy * dy) * il2, 0.0, 1.0)
            ex, ey = wx - t * dx, wy - t * dy
            d2 = ex * ex + ey * ey
            k = d2.argmin(axis=2)[..., None]
            inside = ((wy < 0.0) != (by > qy)) & (wx < wy * slope) & s.valid
            sign = np.where(inside.sum(axis=2) & 1, -1.0, 1.0)
            ekx = np.take_along_axis(ex, k, 2)[..., 0]
            eky = np.take_along_axis(ey, k, 2)[..., 0]
            dist = np.sqrt(ekx * ekx + eky * eky)
            d = sign * dist - R
            # ∇d: radial from a vertex or along the edge normal; both are e/‖e‖·sign
            # off the polygon's boundary, which is all the law needs where d > 0.
            w = np.where(d < D, k2 * (1.0 / D - 1.0 / np.maximum(d, 1e-9 * D)), 0.0)
            w = w * sign / np.maximum(dist, 1e-12)
            grad[:, 0] += (w * ekx).sum(axis=1)
            grad[:, 1] += (w * eky).sum(axis=1)
            clear = np.minimum(clear, d.min(axis=1))
        min_clear = np.minimum(min_clear, clear)
        u = -grad - xi * v
        v_new = v + u * dt
        speed = np.sqrt((v_new * v_new).sum(axis=1))
        v_new *= np.minimum(1.0, vmax / np.maximum(speed, 1e-300))[:, None]
        q = q + 0.5 * (v + v_new) * dt
        v = v_new
    return q, min_clear
