"""Tracking a moving target among moving obstacles (Ch. 4, (4.3.4), Fig. 4.3).

Point mass ``q̇r = vr``, ``v̇r = u`` (4.2.1) and the law (4.3.4)::

    u = −∇Pa(qr − q'g) − ∇Pr(qr − qoi) − ξ(vr − v'g) + v̇'g

with ``Pa = (ka/2)‖·‖²`` (4.3.5) and the log barrier ``Pr`` (4.3.7, gain ``kr``,
range ``D``), summed over the obstacles (under Assumption 7 at most one term is
active).  The desired trajectory ``q'g`` (Fig. 4.3):

- **track** — the robot is outside every repelling region ``Ω̄oi``
  (clearance ``d ≥ D``): ``q'g = qg``, ``v'g = vg``, ``v̇'g = v̇g``.
- **ride** — at the instant ``t'`` the robot enters ``Ω̄oi`` (clearance ``d < D``)
  the desired point is chosen once: ``q'g(t') = qg(t')`` if the target is outside
  ``Ω̄oi``, else ``q'g(t') = q* + ε(qg − qoi)`` with ``q*`` where the ray from ``qoi``
  through ``qg`` crosses ``bd(Ω̄oi)``.  While the robot stays inside,
  ``v'g = voi`` and ``v̇'g = v̇oi``: ``q'g`` rides with the obstacle (it is stored
  relative to the obstacle's reference point).  On leaving, back to **track**.

With this choice ``V1 = ½‖vr − v'g‖² + Pa(qr − q'g) + Pr`` has
``V̇1 = −ξ‖vr − v'g‖² ≤ 0`` (4.3.18) in both stages, so ``V1`` can only jump at the
switches (and when a target's velocity jumps).

Interpretations (documented choices where the thesis is silent):

- **Case (a) is frozen too.**  The text sets ``q'g(t') = qg(t')`` and ``v'g = voi``
  "as long as" the robot is inside, so in case (a) ``q'g`` is the target's position at
  entry, carried by the obstacle, not the live target: that is what makes (4.3.18)
  hold.  ``q'g`` lies outside ``Ω̄oi``, so the robot leaves in finite time and
  resumes tracking the live target.
- **"Target inside Ω̄oi"** means the target point, taken as a robot centre, is in the
  enlarged set: clearance of ``qg`` (robot radius subtracted) ``< D``.  For a circle
  of radius ``Roi`` centred at ``qoi`` that is ``‖qg − qoi‖ < Roi + R + D`` and
  ``q* = qoi + (Roi + R + D)·(qg − qoi)/‖qg − qoi‖``.
- **Other shapes**: ``qoi`` is the shape's reference point (centre or area
  centroid) and ``q*`` the first point of the ray where the clearance reaches ``D``
  (bracketed by doubling, then bisection; exact for convex shapes).  If the target
  sits on the reference point the ray points from ``qoi`` to the robot instead.
- **Hysteresis** (gain ``hysteresis`` = h, default 0 = the thesis's rule): the robot
  leaves the ride stage only when its clearance reaches ``D + h``.  In the band
  ``D ≤ d < D + h`` ``Pr = 0`` and ``q'g`` still rides, so (4.3.18) holds there too;
  the band stops the enter/leave chattering of a robot skirting the boundary.  The
  entry rule then uses the outer boundary ``D + h``: "target inside" means its
  clearance is below ``D + h`` and ``q*`` lies at clearance ``D + h``, so that
  ``q'g`` lies beyond the band and the robot does leave it.
  Telemetry ``switches`` counts entries and exits.
- **Several regions** (Assumption 7 violated): the robot rides with the obstacle
  of least clearance and keeps it until it leaves that region.
- **Initial configuration** (§4.3, "in the same logic"): ``init`` applies the entry
  rule to a robot that starts inside a repelling region.
- ``u`` is clipped to ``world.limits.max_accel`` when the model has one.  A dynamic
  unicycle runs ``u`` through the compensator (4.4.2) of :mod:`sandbox.core.robots.models`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field

from sandbox.core.controllers.channels import Marker, event, hysteresis_band, point, scalar
from sandbox.core.controllers.common import POTENTIAL_CHANNELS, clip_norm
from sandbox.core.controllers.registry import (
    ControllerSpec,
    DesignInputs,
    FieldSpec,
    GainDesign,
    MonitorRule,
)
from sandbox.core.fields.potentials import attractive, repulsive
from sandbox.core.palette import ROSE, TEAL
from sandbox.core.rows import row_dot, row_norm
from sandbox.core.types import Array, BoolArray, Command, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = ["SPEC", "TrackingMemory", "TrackingParams", "boundary_point", "init", "step"]

TRACK, RIDE = 0, 1
_BISECT = 60


class TrackingParams(BaseModel):
    """Gains of (4.3.4); defaults are the thesis's §4.4.2 values."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    #: The gains of the desired point held while riding (Fig. 4.3): the region entered
    #: (D), its exit band (hysteresis) and the offset ``q'g − qoi`` set at entry (epsilon).
    memory_gains: ClassVar[frozenset[str]] = frozenset({"D", "epsilon", "hysteresis"})
    ka: float = Field(
        100.0, gt=0, le=1e4, description="Attractive gain ka in Pa = (ka/2)‖qr − q'g‖² (4.3.5)."
    )
    kr: float = Field(
        20.0, gt=0, le=1e4, description="Repulsive gain kr of the log barrier (4.3.7)."
    )
    D: float = Field(
        1.0, gt=0, le=1e4, description="Repelling range D (m): Pr = 0 for clearance d ≥ D."
    )
    xi: float = Field(
        80.0, gt=0, le=1e4, description="Damping ξ (1/s) on the velocity error vr − v'g (4.3.4)."
    )
    epsilon: float = Field(
        0.1,
        gt=0,
        le=10,
        description="ε of Fig. 4.3: q'g = q* + ε(qg − qoi) lies just outside the repelling "
        "region when the target is inside it.",
    )
    hysteresis: float = Field(
        0.0,
        ge=0,
        le=1e4,
        description="Hysteresis band h (m) of the desired-point switch: the robot starts "
        "riding when its clearance falls below D and stops when it reaches D + h "
        "(0: the thesis's literal rule, exit at D).",
    )


@dataclass(frozen=True)
class TrackingMemory:
    """Per-robot state of the desired trajectory.

    Attributes:
        obstacle: index of the obstacle the robot rides with, −1 while tracking.
        target_inside: the entry decision: the target was inside ``Ω̄oi`` at ``t'``.
        offset: ``q'g − qoi`` while riding (NaN while tracking).
        t_enter: time of the latest entry (NaN before any).
        switches: how many times the robot has entered or left a region.
    """

    obstacle: npt.NDArray[np.int64]
    target_inside: BoolArray
    offset: Array
    t_enter: Array
    switches: npt.NDArray[np.int64]


def _clearance_to(world: WorldView, i: int, points: Array) -> Array:
    """Robot clearance ``(K,)`` of centres ``points`` ``(K, dim)`` to obstacle ``i``."""
    return world.obstacles.distance(points).value[:, i] - world.radius


def boundary_point(world: WorldView, i: int, qg: Array, fallback: Array, D: float) -> Array:
    """``q*`` ``(K, dim)``: where the ray from obstacle ``i``'s reference through ``qg``
    reaches clearance ``D`` (the boundary of ``Ω̄oi``).

    ``fallback`` ``(K, dim)`` gives the ray's direction where ``qg`` is the reference.
    """
    ref = world.obstacles.reference[i]
    ray = qg - ref
    norm = row_norm(ray)
    alt = fallback - ref
    alt_norm = row_norm(alt)
    unit = np.where(
        (norm > 1e-12)[:, None],
        ray / np.maximum(norm, 1e-300)[:, None],
        alt / np.maximum(alt_norm, 1e-300)[:, None],
    )
    lo = np.zeros(len(qg))
    hi = np.full(len(qg), max(D + world.radius, 1.0))
    for _ in range(60):  # bracket: the clearance grows without bound along the ray
        short = _clearance_to(world, i, ref + hi[:, None] * unit) < D
        if not np.any(short):
            break
        hi = np.where(short, 2.0 * hi, hi)
    for _ in range(_BISECT):
        mid = 0.5 * (lo + hi)
        inside = _clearance_to(world, i, ref + mid[:, None] * unit) < D
        lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
    out: Array = ref + hi[:, None] * unit
    return out


def _enter(
    world: WorldView,
    q: Array,
    goal: Array,
    d: Array,
    candidates: BoolArray,
    params: TrackingParams,
    obstacle: npt.NDArray[np.int64],
    target_inside: BoolArray,
    offset: Array,
) -> BoolArray:
    """Apply the entry rule of Fig. 4.3 to ``candidates`` in place; returns who entered."""
    entering = candidates & np.any(d < params.D, axis=1)
    for i in np.unique(np.argmin(d, axis=1)[entering]):
        rows = np.flatnonzero(entering & (np.argmin(d, axis=1) == i))
        qg = goal[rows]
        ref = world.obstacles.reference[i]
        exit_at = params.D + params.hysteresis
        inside = _clearance_to(world, int(i), qg) < exit_at
        desired = qg.copy()
        if np.any(inside):
            qstar = boundary_point(world, int(i), qg[inside], q[rows][inside], exit_at)
            desired[inside] = qstar + params.epsilon * (qg[inside] - ref)
        obstacle[rows] = i
        target_inside[rows] = inside
        offset[rows] = desired - ref
    return entering


def _desired(
    world: WorldView, memory_obstacle: npt.NDArray[np.int64], offset: Array
) -> tuple[Array, Array, Array]:
    """``q'g``, ``v'g``, ``v̇'g`` for riding rows (NaN elsewhere)."""
    n, dim = offset.shape
    qd = np.full((n, dim), np.nan)
    vd = np.full((n, dim), np.nan)
    ad = np.full((n, dim), np.nan)
    for i in np.unique(memory_obstacle[memory_obstacle >= 0]):
        rows = memory_obstacle == i
        qd[rows] = world.obstacles.reference[i] + offset[rows]
        vd[rows] = world.obstacle_velocity[i]
        ad[rows] = world.obstacle_accel[i]
    return qd, vd, ad


def init(state: RobotState, world: WorldView, params: TrackingParams) -> TrackingMemory:
    n, dim = state.position.shape
    obstacle = np.full(n, -1, dtype=np.int64)
    target_inside = np.zeros(n, dtype=bool)
    offset = np.full((n, dim), np.nan)
    d = world.clearance(state.position, cutoff=params.D).value
    entered = np.zeros(n, dtype=bool)
    if d.shape[1]:
        entered = _enter(
            world, state.position, world.goal, d, np.ones(n, bool), params,
            obstacle, target_inside, offset,
        )  # fmt: skip
    t_enter = np.where(entered, world.t, np.nan)
    return TrackingMemory(obstacle, target_inside, offset, t_enter, np.zeros(n, dtype=np.int64))


def step(
    state: RobotState, world: WorldView, t: float, params: TrackingParams, memory: TrackingMemory
) -> tuple[Command, TrackingMemory, Telemetry]:
    """(4.3.4) for a batch (see the module doc)."""
    q, v = state.position, state.velocity
    n = state.n
    obstacle = memory.obstacle.copy()
    target_inside = memory.target_inside.copy()
    offset = memory.offset.copy()
    t_enter = memory.t_enter.copy()

    dist = world.clearance(q, cutoff=params.D)
    d = dist.value
    pr = repulsive(dist, params.D, params.kr)
    was_riding = obstacle >= 0
    exited = np.zeros(n, dtype=bool)
    entered = np.zeros(n, dtype=bool)
    if d.shape[1]:
        own = np.take_along_axis(d, np.maximum(obstacle, 0)[:, None], axis=1)[:, 0]
        exited = was_riding & (own >= params.D + params.hysteresis)
        obstacle[exited] = -1
        offset[exited] = np.nan
        entered = _enter(
            world, q, world.goal, d, obstacle < 0, params, obstacle, target_inside, offset
        )
        t_enter[entered] = t
    else:
        obstacle[:] = -1
    riding = obstacle >= 0
    target_inside[~riding] = False
    switches = memory.switches + exited + entered

    qd, vd, ad = _desired(world, obstacle, offset)
    qd = np.where(riding[:, None], qd, world.goal)
    vd = np.where(riding[:, None], vd, world.goal_velocity)
    ad = np.where(riding[:, None], ad, world.goal_accel)

    pa = attractive(q, qd, 0.5 * params.ka)  # (4.3.5): k = ka/2
    ev = v - vd
    u = -pa.gradient - pr.gradient - params.xi * ev + ad  # (4.3.4)
    u = clip_norm(u, world.limits.max_accel)

    V1 = 0.5 * row_dot(ev, ev) + pa.value + pr.value  # (4.3.18)
    telemetry = Telemetry(
        stage=riding.astype(np.int64),
        stage_names=SPEC.stage_names,
        lyapunov=V1,
        points={"desired_goal": qd.copy()},
        scalars={
            "Pa": pa.value,
            "Pr": pr.value,
            "tracking_error": row_norm(q - world.goal),
            "desired_error": row_norm(q - qd),
            "obstacle": np.where(riding, obstacle, -1).astype(float),
            "switches": switches.astype(float),
        },
        events={
            "enter_region": entered,
            "exit_region": exited & ~entered,
            "target_in_region": entered & target_inside,
        },
    )
    memory = TrackingMemory(obstacle, target_inside, offset, t_enter, switches)
    return Command("accel", u), memory, telemetry


def field(params: TrackingParams) -> FieldSpec:
    """``Pa = (ka/2)‖q − qg‖²`` (4.3.5), i.e. ``k1 = ka/2``, and (4.3.7) with ``kr``, ``D``."""
    return FieldSpec(0.5 * params.ka, params.kr, params.D, {"k1": "ka/2", "k2": "kr", "D": "D"})


def critical_damping(params: TrackingParams, inputs: DesignInputs) -> TrackingParams:
    """``ξ = 2√ka``: ``Pa = (ka/2)‖s‖²`` critically damped (Lemma 3 of Ch. 6, (6.3.9))."""
    return TrackingParams(**{**params.model_dump(), "xi": 2.0 * math.sqrt(params.ka)})


SPEC = ControllerSpec(
    kind="tracking",
    title="Target tracking among moving obstacles (Ch. 4)",
    chapter="Ch. 4, (4.3.4), Fig. 4.3",
    params=TrackingParams,
    output="accel",
    dims=frozenset({2, 3}),
    stage_names=("track", "ride"),
    init=init,
    step=step,
    description=(
        "u = −∇Pa(qr − q'g) − ∇Pr − ξ(vr − v'g) + v̇'g: track a moving target qg with "
        "feed-forward of its velocity and acceleration. When the robot enters an "
        "obstacle's repelling region the desired point q'g is fixed once (the target, or "
        "just outside the region on the ray from the obstacle through the target when "
        "the target is inside it) and rides with the obstacle until the robot leaves; "
        "V1 = ½‖vr − v'g‖² + Pa + Pr is then nonincreasing (4.3.18)."
    ),
    field=field,
    lyapunov="V1 = ½‖vr − v'g‖² + Pa + Pr (4.3.18)",
    monitors=(MonitorRule("lyapunov", "(4.3.18): V̇1 = −ξ‖vr − v'g‖² ≤ 0 between switches"),),
    theorem_gains=GainDesign("ξ = 2√ka (Lemma 3 of Ch. 6)", critical_damping),
    conditions=("lemma-6.3", "assumption-7"),
    tracked="tracking_error",
    channels=(
        point("desired_goal", "desired point q'g (Fig. 4.3)", TEAL),
        *POTENTIAL_CHANNELS,
        scalar("tracking_error", "distance to the target ‖qr − qg‖", "m"),
        scalar("desired_error", "‖qr − q'g‖", "m"),
        scalar("obstacle", "obstacle ridden with (−1: none)"),
        scalar("switches", "region entries and exits so far"),
        event("enter_region", "entered a repelling region"),
        event("exit_region", "left a repelling region"),
        event("target_in_region", "entered with the target inside the region"),
    ),
    overlays=(
        Marker("desired_goal"),
        hysteresis_band("desired-point switch and its hysteresis band", "D", ROSE),
    ),
)
