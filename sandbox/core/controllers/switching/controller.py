"""The two-stage switching controller with a planned goal (Ch. 2, §2.3).

Robot ``q̇r = vr``, ``v̇r = u1`` and planned goal ``q̇p = u2`` (2.3.1).

- **Stage A** (normal): the standard law (2.1.6) ``u1 = −∇Pa − ∇Pr − ξvr`` with
  ``Pa = k1‖q − qg‖²`` (2.1.3) and the log barrier ``Pr`` (2.1.5, gain ``k2``,
  range ``D``); ``qp = qg``, ``u2 = 0``.
- **Trapped** (Definition 7): ``0 < min_i d_i(qr) < D`` (in the repelling region,
  not in an obstacle), ``‖vr‖ ≤ σ`` and ``‖u1‖ ≤ σ``.  The robot then enters
  **stage B** at ``t_AB``: ``qp(t_AB) = qr(t_AB)``, ``u1 = −ka(qr − qp) − ξvr``
  (2.3.2) and ``u2`` of (2.3.3)::

      u2 = δ²·n⊥·min(ξ − γ, ka·γ) / ((γ(1 + ξ) + ka)(‖vr‖ + ‖qr − qp‖ + 1))

  with ``n⊥`` tangent to the equipotential ``Pr = Pr(qp(t_AB))``
  (:mod:`sandbox.core.controllers.switching.plan`: the 2-D ``direction`` gain
  picks ``T = ±ẑ``, the 3-D tangent ``T`` is fixed at ``t_AB``).
- ``δ = 0`` (``qp`` stops) once ``Pa(qp(t_AB)) − Pa(qp(t)) ≥ σ`` (2.3.5).
- Back to **stage A** when ``V(t) < V(t_AB)``, ``V = Pa + Pr + ½‖vr‖²``; then
  ``qp = qg``.  Stage A may trap the robot again at another local minimum; each
  entry into stage B is a ``trapped`` event.

Interpretations (documented choices where the thesis is silent):

- **Time step.**  ``qp`` is advanced by ``u2`` evaluated at the current state over
  the engine's step ``world.dt`` (explicit Euler), then projected back onto its
  level set by Newton steps along ``∇Pr`` (the digest's interpretation: plain
  integration drifts off the level set).
- **Arming the return to A.**  ``V < V(t_AB)`` is tested only after (2.3.5) has
  stopped ``qp``, as in the proof of Theorem 2.3.4 (``t_BA > t*``).  Definition 7
  lets the robot still creep at ``‖vr‖ ≤ σ`` when it is declared trapped, so ``V``
  keeps falling by a hair for a few steps after ``t_AB``; testing at once would
  chatter between A and B at the same local minimum.
- **A level curve that closes** without a point of lower ``Pa`` (the goal is not
  reachable from it, e.g. the goal itself sits in a repelling region): once ``qp``
  has travelled more than ``4ε`` and comes back within ``ε/2`` of ``qp(t_AB)``,
  ``qp`` stops and stage B holds the robot there (event ``level_set_closed``)
  instead of cycling forever.
- **Vanishing ∇Pr** along the curve: see :mod:`~sandbox.core.controllers.switching.plan`
  (coast on the last direction).  Every robot-wise branch is a mask; stage-B work
  runs only on the rows in stage B.
- **δ.**  The bound (2.3.4) ``δ < sqrt(λmin(Q)/λmax(Q))·min(ε, v̄r)`` with
  ``Q = [[1, γ], [γ, ka + γξ]]`` is ≈ 0.092 for the §2.4 gains and ``ε = 0.3``:
  ``qp`` would crawl at ≈ 2 mm/s.  The default ``δ = 1.5`` moves ``qp`` at
  ≈ 0.3 m/s, where the tracking error ``‖qr − qp‖`` stays below ≈ 0.2 m, inside
  the ε band (tests check it on the Fig. 2.9 scenario).  Telemetry reports both.
- **ε** (2.3.6) is the half-width of the band around the followed equipotential
  that must stay clear of obstacles; default 0.3 m, conservative for ``D = 1.5``
  and ``R = 0.5``, where a trapped robot sits ≈ 0.9–1.1 m clear of the obstacle.
- ``u1`` is clipped to ``world.limits.max_accel`` when the model has one.
- **Unicycle-type robots** (§2.5) run this law through the heading adapter (2.5.2)
  of :mod:`sandbox.core.robots.models`, which sets the robot's speed to ``‖u1‖`` in one
  step.  The damping term ``−ξvr`` evaluated with the previous step's velocity
  then closes a discrete loop ``v_{k+1} = F − ξ v_k`` whose gain ``−ξ`` diverges for
  ``ξ ≥ 1``.  ``velocity_command = True`` solves the loop instead: ``vr = u1`` gives
  ``u1 = F/(1 + ξ)`` with ``F = −∇Pa − ∇Pr`` (A) or ``−ka(qr − qp)`` (B).  Off by
  default: double integrators integrate ``u1`` as an acceleration.

Files: gains and the δ bound in :mod:`~sandbox.core.controllers.switching.params`, the
planned goal's geometry (tangent ``T``, ``n⊥``, Newton projection, level-set kinks)
in :mod:`~sandbox.core.controllers.switching.plan`, the memory and the all-stage-A step
both paths share in :mod:`~sandbox.core.controllers.switching.memory`, the compiled
step (used when :func:`sandbox.core.compiled.numba_enabled`; this module's numpy
step is its reference) in :mod:`~sandbox.core.controllers.switching.compiled`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from sandbox.core.compiled import numba_enabled
from sandbox.core.controllers.channels import Channel, LevelCurve, Marker, event, point, scalar
from sandbox.core.controllers.common import POTENTIAL_CHANNELS, clip_norm, gains_field, kinetic
from sandbox.core.controllers.registry import ControllerSpec, MonitorRule
from sandbox.core.controllers.switching import compiled
from sandbox.core.controllers.switching.memory import (
    STAGE_A,
    STAGE_B,
    STAGE_B_SCALARS,
    STAGE_NAMES,
    SwitchingMemory,
    init,
    memory_arrays,
    stage_a,
    step_telemetry,
)
from sandbox.core.controllers.switching.params import SwitchingParams, delta_bound, vt_floor
from sandbox.core.controllers.switching.plan import (
    TINY,
    escape_tangent,
    perp_direction,
    project_to_level,
)
from sandbox.core.fields.potentials import attractive, repulsive
from sandbox.core.palette import AMBER, INK
from sandbox.core.rows import row_dot, row_norm
from sandbox.core.types import Command, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = ["SPEC", "SwitchingMemory", "SwitchingParams", "delta_bound", "init", "step"]


def _sign(params: SwitchingParams) -> float:
    return 1.0 if params.direction == "ccw" else -1.0


def _advance_planned_goal(
    m: dict[str, Any],
    idx: npt.NDArray[np.intp],
    state: RobotState,
    world: WorldView,
    params: SwitchingParams,
    dt: float,
) -> None:
    """Move ``qp`` of the stage-B rows ``idx`` by (2.3.3) over ``dt``; updates ``m`` in place."""
    q, v = state.position[idx], state.velocity[idx]
    qp = m["qp"][idx]
    dim = q.shape[1]
    tangent = m["tangent"][idx] if dim == 3 else None
    moving = ~(m["stopped"][idx] | m["closed"][idx])
    e = q - qp
    denom = (params.gamma * (1.0 + params.xi) + params.ka) * (row_norm(v) + row_norm(e) + 1.0)
    speed = params.delta**2 * min(params.xi - params.gamma, params.ka * params.gamma) / denom
    nperp, ok = perp_direction(m["grad"][idx], _sign(params), tangent)
    move = moving & ok & (dt > 0.0)
    if not np.any(move):
        return
    sub = idx[move]
    start = qp[move]
    target = start + (speed[move] * dt)[:, None] * nperp[move]
    proj, grad, err = project_to_level(
        world,
        target,
        m["level"][sub],
        None if tangent is None else tangent[move],
        D=params.D,
        k2=params.k2,
        max_step=0.5 * params.epsilon,
    )
    bad = ~np.isfinite(err)  # landed in an obstacle: keep the previous point
    proj[bad] = start[bad]
    err[bad] = m["level_error"][sub][bad]
    has_grad = row_norm(grad) > TINY
    m["grad"][sub[has_grad]] = grad[has_grad]
    m["qp"][sub] = proj
    m["level_error"][sub] = err
    m["travelled"][sub] += row_norm(proj - start)
    # (2.3.5): δ = 0 once Pa(qp(t_AB)) − Pa(qp(t)) ≥ σ.
    pa = attractive(proj, world.goal[sub], params.k1).value
    m["stopped"][sub] |= m["Pa_AB"][sub] - pa >= params.sigma
    back = row_norm(proj - m["switch_point"][sub])
    closed = (m["travelled"][sub] > 4.0 * params.epsilon) & (back < 0.5 * params.epsilon)
    m["closed"][sub] |= closed & ~m["stopped"][sub]


def step(
    state: RobotState, world: WorldView, t: float, params: SwitchingParams, memory: SwitchingMemory
) -> tuple[Command, SwitchingMemory, Telemetry]:
    """One call per engine step for a batch (see the module doc)."""
    if numba_enabled():
        return compiled.step(state, world, t, params, memory)
    q, v = state.position, state.velocity
    n, dim = q.shape
    dt = world.dt
    goal = world.goal

    dist = world.clearance(q, cutoff=params.D)
    pa = attractive(q, goal, params.k1)
    pr = repulsive(dist, params.D, params.k2)
    dmin = dist.value.min(axis=1) if dist.value.shape[1] else np.full(n, np.inf)
    u_std = -(pa.gradient + pr.gradient) - params.xi * v
    # (2.5.2) realises u1 as the velocity itself: solve the loop v = u1 = −∇P − ξu1.
    u_std_v = -(pa.gradient + pr.gradient) / (1.0 + params.xi) if params.velocity_command else u_std
    V = pa.value + pr.value + kinetic(state)
    speed = row_norm(v)
    trapped = (
        (memory.stage != STAGE_B)
        & (dmin > 0.0)
        & (dmin < params.D)
        & (speed <= params.sigma)
        & (row_norm(u_std_v) <= params.sigma)
    )  # Definition 7
    if not (memory.stage == STAGE_B).any() and not trapped.any():
        return stage_a(memory, world, params, u_std_v if params.velocity_command else u_std,
                       pa.value, pr.value, V, trapped)  # fmt: skip

    m = memory_arrays(memory)
    was_b = m["stage"] == STAGE_B
    closed_before = m["closed"].copy()

    # Stage B: the planned goal slides along its equipotential.
    idx_b = np.flatnonzero(was_b)
    if idx_b.size:
        _advance_planned_goal(m, idx_b, state, world, params, dt)

    # B → A once (2.3.5) has stopped qp and V fell below V(t_AB); A → B when trapped.
    to_a = was_b & m["stopped"] & (m["V_AB"] > V)

    if np.any(to_a):
        m["stage"][to_a] = STAGE_A
        m["qp"][to_a] = goal[to_a]
        m["t_switch"][to_a] = t
    m["qp"][m["stage"] == STAGE_A] = goal[m["stage"] == STAGE_A]  # a moving goal
    if np.any(trapped):
        g = pr.gradient[trapped]
        fallback = -pa.gradient[trapped]  # equal to ∇Pr at a stationary point (2.1.7)
        weak = row_norm(g) <= TINY
        g[weak] = fallback[weak]
        m["stage"][trapped] = STAGE_B
        m["qp"][trapped] = q[trapped]
        m["level"][trapped] = pr.value[trapped]
        m["V_AB"][trapped] = V[trapped]
        m["Pa_AB"][trapped] = pa.value[trapped]
        m["switch_point"][trapped] = q[trapped]
        m["t_switch"][trapped] = t
        m["grad"][trapped] = g
        if dim == 3:
            m["tangent"][trapped] = escape_tangent(g, _sign(params))
        m["stopped"][trapped] = False
        m["closed"][trapped] = False
        m["travelled"][trapped] = 0.0
        m["level_error"][trapped] = 0.0

    in_b = m["stage"] == STAGE_B
    e = q - m["qp"]
    if params.velocity_command:
        u_b = -params.ka * e / (1.0 + params.xi)
        u = np.where(in_b[:, None], u_b, u_std_v)
    else:
        u = np.where(in_b[:, None], -params.ka * e - params.xi * v, u_std)
    u = clip_norm(u, world.limits.max_accel)

    nan = np.full(n, np.nan)
    err_norm = row_norm(e)
    vt = 0.5 * (
        row_dot(v, v)
        + 2.0 * params.gamma * row_dot(e, v)
        + (params.ka + params.gamma * params.xi) * err_norm**2
    )  # (2.3.7)
    delta_now = np.where(m["stopped"] | m["closed"], 0.0, params.delta)
    stage_b = (m["V_AB"], vt, err_norm, m["level_error"], delta_now)
    telemetry = step_telemetry(
        m["stage"], m["switch_point"], V=V, pa=pa.value, pr=pr.value,
        planned=np.where(in_b[:, None], m["qp"], np.nan),
        stage_b={k: np.where(in_b, x, nan) for k, x in zip(STAGE_B_SCALARS, stage_b, strict=True)},
        level=np.where(in_b, m["level"], nan), trapped=trapped, switch_ab=trapped.copy(),
        switch_ba=to_a, closed=m["closed"] & ~closed_before, params=params, world=world,
    )  # fmt: skip
    return Command("accel", u), SwitchingMemory(**m), telemetry


SPEC = ControllerSpec(
    kind="switching",
    title="Switching control with a planned goal (Ch. 2)",
    chapter="Ch. 2, §2.3 (2.3.2)–(2.3.5)",
    params=SwitchingParams,
    output="accel",
    dims=frozenset({2, 3}),
    stage_names=STAGE_NAMES,
    init=init,
    step=step,
    description=(
        "Stage A runs the standard law u1 = −∇Pa − ∇Pr − ξv. When the robot is trapped "
        "(Definition 7: at rest in a repelling region with ‖u1‖ ≤ σ) stage B sets a "
        "planned goal qp at the robot and slides it along the equipotential of Pr while "
        "the robot tracks it (2.3.2)–(2.3.3); qp stops once its Pa has dropped by σ "
        "(2.3.5) and the law returns to stage A when V = Pa + Pr + ½‖v‖² is below its "
        "value at the switch."
    ),
    field=gains_field,
    lyapunov="V = Pa + Pr + ½‖v‖² (Lemma 2.3.3); VT (2.3.7) in stage B",
    monitors=(
        MonitorRule("lyapunov", "stage A (2.1.6): V̇ = −ξ‖v‖² ≤ 0", stages=("A",)),
        MonitorRule(
            "VT",
            "stage B (2.3.9): V̇T ≤ min(ξ − γ, kaγ)(δ² − ‖v‖² − ‖qr − qp‖²)",
            stages=("B",),
            floor=vt_floor,
        ),
    ),
    conditions=(
        "lemma-2.3.1-1",
        "lemma-2.3.1-2",
        "remark-2.3.2-3",
        "eq-2.3.4",
        "lemma-2.3.2",
        "remark-2.2.1",
        "sensor-range",
    ),
    channels=(
        point("planned_goal", "planned goal qp (2.3.3)", AMBER),
        point("switch_point", "switch point (A → B)", INK),
        *POTENTIAL_CHANNELS,
        scalar("V_AB", "V at the switch A → B"),
        scalar("VT", "VT (2.3.7)"),
        scalar("tracking_error", "‖qr − qp‖ in stage B", "m"),
        scalar("level_error", "Pr(qp) − its level at the switch"),
        scalar("delta", "δ of (2.3.4)", "m"),
        scalar("delta_bound", "bound on δ (2.3.4)", "m"),
        Channel("repulsive", "contour", "level of Pr that qp follows (2.3.3)"),
        event("trapped", "trapped (Definition 7)"),
        event("switch_AB", "switch A → B"),
        event("switch_BA", "switch B → A"),
        event("level_set_closed", "qp went round the level set"),
    ),
    overlays=(
        Marker("planned_goal"),
        Marker("switch_point"),
        LevelCurve("repulsive", "planned_goal"),
    ),
)
