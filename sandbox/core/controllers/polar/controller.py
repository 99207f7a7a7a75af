"""The polar-coordinate unicycle controller with saturation (Ch. 5, §5.3).

Kinematic unicycle ``ẋ = v cos θ``, ``ẏ = v sin θ``, ``θ̇ = ω`` with ``|v| ≤ v̄r``,
``|ω| ≤ ω̄r`` (5.2.1, 5.2.8); ``v̄r``, ``ω̄r`` are the model's ``max_speed`` and
``max_turn_rate`` (``world.limits``).  Output: a twist ``[vr, ωr]``.

- **Tracking** (5.3.1): ``vr = v̄r`` while ``ρrg > D``, else ``0``;
  ``ωr = sat(−k·Φ(θr − φrg) + φ̇rg, ω̄r)`` with ``ρrg = ‖qg − qr‖``,
  ``φrg = atan2(yg − yr, xg − xr)`` and ``φ̇rg`` from (5.2.6)::

      φ̇rg = (−vr sin(θr − φrg) + vg sin(θg − φrg)) / ρrg

- **Avoidance** (5.3.16): ``vr = v̄r``,
  ``ωr = sat(−ko·Φ(θr − φoir) + φ̇oir, ω̄r)`` with ``φoir`` the direction from the
  nearest obstacle to the robot and ``φ̇oir`` from (5.2.7)::

      φ̇oir = (−voi sin(θoi − φoir) + vr sin(θr − φoir)) / ρoir

- **Switching** (§5.3.3): avoidance while ``ρoir ≤ Do + Rio + Rr``, else tracking.
- **Avoidance heading** (gain ``avoidance``): ``radial`` (default) is (5.3.16) as
  above; ``tangential`` replaces ``φoir`` by a boundary-following heading ``ψ`` (the
  target's line of sight where it points away from the obstacle, else the edge of a
  cone about ``φoir`` on the target's side), with its rate ``ψ̇``
  (:mod:`~sandbox.core.controllers.polar.avoid`).  The radial heading makes the
  switch chatter when the target lies behind the obstacle (§5.3.3's transient;
  Fig. 5.5: 75 U-turns); the tangential one passes it with one entry.

``Φ`` wraps to ``(−π, π]`` (5.3.2, :func:`~sandbox.core.robots.models.wrap_angle`) and
``sat(u, ū) = sgn(u)·min(|u|, ū)`` (5.3.3).  With ``ω`` unsaturated the heading
error obeys ``d/dt Φ(θr − φ) = −k·Φ``, i.e. ``Φ(t) = Φ(t0)·e^{−k(t − t0)}`` (5.3.8).

Interpretations (documented choices where the thesis is silent or garbled):

- **The speed rule of (5.3.1)** reads ``vr = v̄r if ρrg ≤ D``; the proof of
  Theorem 5.3.1 drives at ``v̄r`` while ``ρrg > D`` and stops inside, which is what
  is implemented (the digest's interpretation).  With a moving target the robot
  therefore alternates between driving and waiting at ``ρrg ≈ D``.
- **Regulation** (5.3.15, Remark 5.3.1) for a static goal: ``vr = sat(min(ρrg, 1)·kv,
  v̄r)`` with the same ``ωr``; the speed vanishes with ``ρrg`` so the robot comes to
  rest at the goal instead of stopping at ``ρrg = D``.  Gain ``regulation``: ``on``,
  ``auto`` (while the target's velocity is zero) or ``off`` (default, (5.3.1)).
- **Inside D** (gain ``inside_D``): the garbled speed rule of (5.3.1) has two
  readings; ``stop`` (default, above) or ``constant`` (``vr = v̄r`` always, D being
  the bound of Theorem 5.3.1 on the turning radius; the robot then circles the
  target at a radius below D instead of stop-and-go).
- **General obstacle shapes.**  The thesis's obstacles are circles (Assumption 9).
  Here ``φoir`` is the direction of the outward normal of the nearest obstacle at
  the robot (from its nearest boundary point to the robot; for a circle, from its
  centre), and the switch uses the clearance ``d − Rr ≤ Do`` (for a circle,
  ``d − Rr = ρoir − Rio − Rr``: the same test).  ``φ̇oir`` is the rate of turn of
  that normal, ``n⊥ᵀ·H·(vr − voi)`` with ``H`` the Hessian of the distance
  (``(I − nnᵀ)/ρ``, ``ρ`` the distance to the centre of curvature): for a circle
  this is exactly (5.2.7) with ``ρoir`` the centre distance; along a flat edge it
  is 0 and at a vertex ``ρ`` is the distance to the vertex.  Obstacle motion is a
  translation with velocity ``voi``.
- **Hysteresis** (gain ``hysteresis`` = h, default 0 = the thesis's rule): once
  avoiding, the robot keeps avoiding until its clearance exceeds ``Do + h``; the
  obstacle it avoids stays known in that band even beyond the sensor range (with
  §5.4's numbers the sensor reaches exactly ``Do``).  Telemetry ``switches`` counts
  the switches (entries and exits).
- **Sensing.**  An obstacle triggers avoidance only if the robot senses it:
  ``d ≤ Rs`` (sensor range, measured from the robot's centre).  With the §5.4
  values (``Rs = 2``, ``Rr = 1``, ``Do = 1``) both tests coincide.
- **Nearest obstacle.**  Only the obstacle of least clearance is avoided, as the
  thesis treats one obstacle at a time.
- **φ̇ uses the commanded speed** ``vr`` of this step (the one the model applies)
  and the target's / obstacle's velocity at ``t``.  ``ρ`` is floored at 1e-9 m.
- **Lyapunov value** (telemetry): ``V = ½Φ(θr − φrg)²`` in tracking (its
  ``V̇ = −kΦ² ≤ 0`` when unsaturated, proof of Theorem 5.3.1) and the heading part
  ``½Φ(θr − φoir)²`` of (5.3.23) in avoidance (``Pr`` is not specified by the
  thesis, so it is left out).
- **No heading** (a model without one): the heading of the velocity is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sandbox.core.controllers.channels import Marker, event, hysteresis_band, point, scalar
from sandbox.core.controllers.common import default_field
from sandbox.core.controllers.polar.avoid import avoidance_heading, side_line_of_sight
from sandbox.core.controllers.registry import (
    ControllerSpec,
    DesignInputs,
    FieldSpec,
    GainDesign,
    MonitorRule,
)
from sandbox.core.palette import GREY, ROSE
from sandbox.core.robots.models import wrap_angle
from sandbox.core.rows import row_norm
from sandbox.core.types import Array, BoolArray, Command, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = ["SPEC", "PolarMemory", "PolarParams", "init", "saturate", "step"]

_TINY = 1e-9
TRACKING, AVOIDANCE = 0, 1


class PolarParams(BaseModel):
    """Gains of (5.3.1) and (5.3.16); defaults are the thesis's §5.4 values."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    #: The gains of the hysteresis the memory holds: the stage entered within Do, left
    #: beyond Do + hysteresis, and the side of boundary following (avoidance).
    memory_gains: ClassVar[frozenset[str]] = frozenset({"Do", "hysteresis", "avoidance"})
    k: float = Field(
        3.0 * math.pi,
        gt=0,
        le=1e3,
        description="Tracking gain k (1/s) in ωr = sat(−kΦ(θr − φrg) + φ̇rg, ω̄r) (5.3.1).",
    )
    ko: float = Field(
        3.0 * math.pi,
        gt=0,
        le=1e3,
        description="Avoidance gain ko (1/s) in ωr = sat(−koΦ(θr − φoir) + φ̇oir, ω̄r) (5.3.16).",
    )
    D: float = Field(
        0.1,
        gt=0,
        le=1e4,
        description="Position tracking bound D (m): the robot drives at v̄r while ρrg > D "
        "and stops inside (5.3.1, Theorem 5.3.1).",
    )
    Do: float = Field(
        1.0,
        gt=0,
        le=1e4,
        description="Avoidance range Do (m): avoidance (5.3.16) is active while "
        "ρoir ≤ Do + Rio + Rr, i.e. the robot's clearance is at most Do (§5.3.3).",
    )
    hysteresis: float = Field(
        0.0,
        ge=0,
        le=1e4,
        description="Hysteresis band h (m) of the track/avoid switch: avoidance starts at "
        "clearance Do and ends only beyond Do + h (0: the thesis's literal rule).",
    )
    avoidance: Literal["radial", "tangential"] = Field(
        "radial",
        description="Heading of the avoidance law (5.3.16): 'radial' steers to φoir, straight "
        "away from the obstacle (the thesis); 'tangential' follows the obstacle's boundary on "
        "the target's side and heads for the target once its line of sight points away from "
        "the obstacle (use with hysteresis > 0).",
    )
    regulation: Literal["off", "auto", "on"] = Field(
        "off",
        description="The regulation variant (5.3.15), vr = sat(min(ρrg, 1)·kv, v̄r), for a "
        "static goal: 'on' always, 'auto' while the target does not move, 'off' never "
        "(the tracking speed rule of (5.3.1)).",
    )
    kv: float = Field(
        1.0,
        gt=0,
        le=1e3,
        description="Regulation speed gain kv (1/s) of (5.3.15); the thesis asks kv < ω̄r.",
    )
    inside_D: Literal["stop", "constant"] = Field(
        "stop",
        description="Speed of (5.3.1) within ρrg ≤ D: 'stop' (vr = 0, the reading of "
        "Theorem 5.3.1's proof) or 'constant' (vr = v̄r throughout; D only bounds the "
        "turning radius (v̄r + vg)/ω̄r < D and the robot circles the target).",
    )


@dataclass(frozen=True)
class PolarMemory:
    """The law is memoryless but for the hysteresis: the last stage, the switch count, and
    the side ``σ`` of boundary following kept while the target is hidden (0: none)."""

    stage: np.ndarray
    switches: np.ndarray
    side: np.ndarray


def saturate(u: Array, bound: float | None) -> Array:
    """``sat(u, ū) = sgn(u)·min(|u|, ū)`` (5.3.3); no-op for ``None``."""
    if bound is None:
        return u
    return np.clip(u, -bound, bound)


def _heading(state: RobotState) -> Array:
    if state.heading is not None:
        return np.asarray(state.heading, dtype=float)
    v = state.velocity
    return np.arctan2(v[:, 1], v[:, 0])


def init(state: RobotState, world: WorldView, params: PolarParams) -> PolarMemory:
    zeros = np.zeros(state.n, dtype=np.int64)
    return PolarMemory(np.full(state.n, -1, dtype=np.int64), zeros, zeros.copy())


def _nearest_obstacle(
    q: Array, world: WorldView, params: PolarParams, vr: Array, heading: Array, avoiding: BoolArray
) -> tuple[BoolArray, Array, Array, Array, Array, Array]:
    """Avoidance mask, clearance, its rate ``ρ̇oir``, ``φoir``, ``φ̇oir`` and the nearest
    point, per robot."""
    n = q.shape[0]
    nan2 = np.full((n, 2), np.nan)
    if world.obstacles.m == 0:
        inf = np.full(n, np.inf)
        return np.zeros(n, dtype=bool), inf, np.zeros(n), np.zeros(n), np.zeros(n), nan2
    reach = max(params.Do + params.hysteresis, world.sensor_range - world.radius)
    dist = world.clearance(q, hessian=True, cutoff=reach)
    j = np.argmin(dist.value, axis=1)
    rows = np.arange(n)
    clear = dist.value[rows, j]
    normal = dist.normal[rows, j]
    assert dist.hessian is not None
    hess = dist.hessian[rows, j]
    band = np.where(avoiding, params.Do + params.hysteresis, params.Do)
    sensed = clear + world.radius <= world.sensor_range
    active = (clear <= band) & (sensed | (avoiding & (clear > params.Do)))
    nx, ny = normal[:, 0], normal[:, 1]
    phi = np.arctan2(ny, nx)
    vx, vy = vr * np.cos(heading), vr * np.sin(heading)
    if world.obstacle_velocity.size:
        vo = world.obstacle_velocity[j]
        vx, vy = vx - vo[:, 0], vy - vo[:, 1]
    # ṅ = H·(q̇r − q̇oi); φ̇ = n⊥ᵀ ṅ with n⊥ = (−ny, nx) (for a circle: (5.2.7)).
    hx = hess[:, 0, 0] * vx + hess[:, 0, 1] * vy
    hy = hess[:, 1, 0] * vx + hess[:, 1, 1] * vy
    phi_dot = nx * hy - ny * hx
    rate = nx * vx + ny * vy  # ρ̇oir = nᵀ(q̇r − q̇oi) (5.2.7)
    nearest = np.where(active[:, None], dist.nearest[rows, j], nan2)
    return active, clear, rate, phi, phi_dot, nearest


def step(
    state: RobotState, world: WorldView, t: float, params: PolarParams, memory: PolarMemory
) -> tuple[Command, PolarMemory, Telemetry]:
    """(5.3.1) / (5.3.16) with the switch of §5.3.3, for a batch."""
    q = state.position
    n = state.n
    theta = _heading(state)
    v_max = world.limits.max_speed
    w_max = world.limits.max_turn_rate
    v_bar = float(v_max) if v_max is not None else 1.0

    # Target in polar coordinates (5.2.2, 5.2.3).
    rel = world.goal - q
    rho = row_norm(rel)
    phi_rg = np.arctan2(rel[:, 1], rel[:, 0])
    inside = v_bar if params.inside_D == "constant" else 0.0
    v_track = np.where(rho > params.D, v_bar, inside)  # (5.3.1), interpreted
    regulate = np.full(n, params.regulation == "on")
    if params.regulation == "auto":
        regulate = ~np.any(world.goal_velocity != 0.0, axis=1)
    v_reg = np.minimum(np.minimum(rho, 1.0) * params.kv, v_bar)  # (5.3.15)
    v_track = np.where(regulate, v_reg, v_track)

    # Obstacles: avoidance drives at v̄r (5.3.16); φ̇oir uses that speed.
    v_avoid = np.full(n, v_bar)
    avoid, clear, clear_rate, phi_oir, phi_oir_dot, nearest = _nearest_obstacle(
        q, world, params, v_avoid, theta, memory.stage == AVOIDANCE
    )
    vr = np.where(avoid, v_avoid, v_track)

    # φ̇rg (5.2.6): the rate of the line of sight, e⊥ᵀ(vg − vr)/ρrg.
    gx = world.goal_velocity[:, 0] - vr * np.cos(theta)
    gy = world.goal_velocity[:, 1] - vr * np.sin(theta)
    phi_rg_dot = (np.cos(phi_rg) * gy - np.sin(phi_rg) * gx) / np.maximum(rho, _TINY)

    # The avoidance heading: φoir (5.3.16) or boundary following (polar_avoid).
    side = np.where(memory.stage == AVOIDANCE, memory.side, 0)
    phi_side = side_line_of_sight(
        q, world.goal, world.goal_velocity, params.Do, world.radius, v_bar
    )
    psi, psi_dot, side, _ = avoidance_heading(
        params.avoidance,
        phi_oir,
        phi_oir_dot,
        clear,
        clear_rate,
        phi_rg,
        phi_rg_dot,
        phi_side,
        params.Do,
        side,
    )
    err_rg = wrap_angle(theta - phi_rg)
    err_oir = wrap_angle(theta - psi)
    w_track = -params.k * err_rg + phi_rg_dot
    w_avoid = -params.ko * err_oir + psi_dot
    wr = saturate(np.where(avoid, w_avoid, w_track), w_max)

    stage = np.where(avoid, AVOIDANCE, TRACKING).astype(np.int64)
    phi_error = np.where(avoid, err_oir, err_rg)
    prev = memory.stage
    switches = memory.switches + ((prev >= 0) & (stage != prev))
    telemetry = Telemetry(
        stage=stage,
        stage_names=SPEC.stage_names,
        lyapunov=0.5 * phi_error**2,
        points={"nearest_obstacle_point": nearest},
        scalars={
            "rho_rg": rho,
            "phi_error": phi_error,
            "clearance": clear,
            "phi_dot": np.where(avoid, psi_dot, phi_rg_dot),
            "switches": switches.astype(float),
        },
        events={
            "avoidance_entered": avoid & (prev == TRACKING),
            "tracking_resumed": ~avoid & (prev == AVOIDANCE),
        },
    )
    twist = np.empty((n, 2))
    twist[:, 0], twist[:, 1] = vr, wr
    side = np.where(avoid, side, 0).astype(np.int64)
    return Command("twist", twist), PolarMemory(stage, switches, side), telemetry


def field(params: PolarParams) -> FieldSpec:
    """Ch. 5 descends no potential: an indicative field with range ``Do`` (where
    avoidance starts) and §2.4's gains, drawn for orientation only."""
    return default_field(params.Do, "Do")


def design_5322(params: PolarParams, inputs: DesignInputs) -> PolarParams | None:
    """Theorem 5.3.2's example (5.3.22): ``ko = ω̄r/(2π)``, ``Do = (2 + 2π ln 3)(v̄r + voi)/ω̄r``.

    It makes (5.3.20) hold (``Do − (ln 3/ko)(v̄r + voi) = 2(v̄r + voi)/ω̄r > 0``) and
    puts (5.3.21) on its boundary: ``koπ + (v̄r + voi)/(…) = ω̄r/2 + ω̄r/2 = ω̄r``.
    """
    v, w = inputs.limits.max_speed, inputs.limits.max_turn_rate
    if v is None or w is None:
        return None
    s = v + inputs.obstacle_speed
    ko, do = w / (2.0 * math.pi), (2.0 + 2.0 * math.pi * math.log(3.0)) * s / w
    return PolarParams(**{**params.model_dump(), "ko": ko, "Do": do})


SPEC = ControllerSpec(
    kind="polar",
    title="Polar-coordinate unicycle law with saturation (5.3.1/5.3.16)",
    chapter="Ch. 5, (5.3.1), (5.3.16), §5.3.3",
    params=PolarParams,
    output="twist",
    dims=frozenset({2}),
    stage_names=("tracking", "avoidance"),
    init=init,
    step=step,
    description=(
        "Unicycle at constant speed v̄r steering its heading to the line of sight: "
        "ωr = sat(−kΦ(θr − φrg) + φ̇rg, ω̄r) towards the target (stopping within D), "
        "and ωr = sat(−koΦ(θr − φoir) + φ̇oir, ω̄r) away from the nearest obstacle "
        "while its clearance is at most Do."
    ),
    field=field,
    lyapunov="V = ½Φ(θr − φ)², the heading error (Theorem 5.3.1, (5.3.23)): not a distance to the target",
    monitors=(MonitorRule("lyapunov", "(5.3.9)/(5.3.23): the heading error's V is nonincreasing"),),
    theorem_gains=GainDesign("(5.3.22)", design_5322),
    conditions=("assumption-10", "theorem-5.3.1", "eq-5.3.5", "eq-5.3.20", "eq-5.3.21"),
    tracked="rho_rg",
    channels=(
        point("nearest_obstacle_point", "nearest obstacle point (avoidance)", GREY),
        scalar("rho_rg", "distance to the target ρrg (5.2.2)", "m"),
        scalar("phi_error", "heading error Φ(θr − φ)", "rad"),
        scalar("clearance", "clearance to the nearest obstacle", "m"),
        scalar("phi_dot", "φ̇ of the law's line of sight (5.2.6)/(5.2.7)", "rad/s"),
        scalar("switches", "track/avoid switches so far"),
        event("avoidance_entered", "avoidance started"),
        event("tracking_resumed", "tracking resumed"),
    ),
    overlays=(
        Marker("nearest_obstacle_point"),
        hysteresis_band("track/avoid switch and its hysteresis band", "Do", ROSE),
    ),
)
