"""The time-varying continuous controller with a virtual goal (Ch. 3, §3.2).

Augmented system (3.2.4): robot ``q̇r = vr``, ``v̇r = u``; virtual goal ``q̇d = vd``
with ``qd(t0) = qr(t0)``.

- **Robot** (3.2.12): ``u = −∇Pa(qr − qd) − ∇Pr(qr − qo) − k(vr − vd) + v̇d`` with
  ``Pa = ka‖·‖²`` (3.3.1) and ``Pr(qr − qo)`` the log barrier of the *inside* of the
  virtual circle of radius ``Ds`` about ``qd``: clearance ``Ds − R − ‖qr − qd‖``.
  ``V1 = Pa + Pr + ½‖vr − vd‖²`` (3.2.16) has ``V̇1 = −k‖vr − vd‖²`` (3.2.17), so
  ``‖qr − qd‖ < Ds − R`` (3.2.18).  The robot sees no real obstacle: it is safe
  because ``qd`` stays out of Ω′′o (3.2.24).
- **Virtual goal** (3.2.13)::

      vd = −f1(dis(qd))·∇Pa(qd) − (f1(h1) + f1(h2))·∇Pr(qd, t)⊥ − f1(−h1)f1(−h2)·∇P*r(qd)

  ``h1 = Pa(qd) − P*a(t) + λ1 − γ1``, ``h2 = λ2 − cos θ − γ2``; three stages:
  **free** (descend Pa), **circulating** (qd in the repelling region Ω̄′′o(t): along
  the contour of ``Pr(·, t)``), **leaving** (the exit condition held: along −∇P*r,
  until qd leaves Ω*o).  :mod:`~sandbox.core.controllers.time_varying.law` has the
  law, :mod:`~sandbox.core.controllers.time_varying.geometry` the obstacles.

Decisions where the text is silent or garbled (over-bars and dots were lost):

- **Obstacles** (Definition 14): Ω′o rounds every polygon's concave corners with
  ``rf``; Ω′′o is Ω′o grown by ``Ds``, measured as ``d(q, Ω′o) − Ds``.  Both are
  prepared once per world (``init``) and translated if the world moves.
- **Repulsion of qd** (3.2.5)/(3.2.6): the log barrier of gain ``kr`` on the
  clearance ``d`` to Ω′′o; ``Pr(qd, t)`` has range ``D(t)``, ``P*r`` range
  ``D_star`` (Definition 16 needs ``D_star > Di + ΔD``; sandbox default 2 m).
  Barriers of all obstacles add.
- **D(t)** (3.2.7): ``D(t) = Di + ΔD(1 − e^(−(t − t0)))`` with ``t0`` restarted each
  time qd reaches a repelling region, i.e. when the first term's gate
  ``f1(dis)`` has fallen to ½ (the first term vanishes at the region's boundary,
  where ``∇Pr(qd, t) = 0`` too: without the restart qd stalls there), or enters it
  directly.  Back to ``D = Di`` when qd leaves the region (``t_out``) or Ω*o; qd is
  then outside the region, so ``Pr(qd, t) = 0`` either way.  ``ΔD = 0.5 m`` by
  default: the circulation speed is ``‖∇Pr‖ ≈ kr(1/Di − 1/(Di + ΔD))`` per active
  ``f1(h)``, ≈ 0.3–0.7 m/s.
- **dis** (3.2.3): ``Rs(1 − g(d(qd, Ω̄′′o(t))))`` with the model's sensor range ``Rs``
  and the distance ``max(0, d − D(t))`` to the region.
- **f1** (3.2.10): ``exp(f1_k1 − 1/(f1_k2·s))``, thesis values 1e−14, 1e14 (named
  ``f1_k1``, ``f1_k2``: the thesis calls them k1, k2, which Ch. 2 uses for Pa, Pr).
- **P*a, γ1, γ2** (Definition 17, conditions on γ after (3.2.13)): each is a blend
  ``φ`` of (3.2.8) between its old and new value with ``ke`` from (3.2.11) for the
  jump ``A`` (``|φ − A| ≤ ε`` after ``tδ``).  ``P*a`` stores ``Pa(qd)`` at every
  entry and exit.  ``γ1 = γ2 = γ`` rises to ``λ1/2`` at ``t_attr`` — while
  circulating, once ``P*a`` has settled (``t ≥ t_in + tδ``), when
  ``Pa − P*a + λ1 ≤ λ1/4`` and ``λ2 − cos θ ≤ λ1/4`` — and falls to 0 when qd leaves
  Ω*o (``t_free``) or enters the region again (a failed exit restarts the test).
  The condition is ``Pa ≤ P*a − Δ1`` and ``cos θ ≥ 1 − Δ2`` (Lemma 3.2.2); λ1 = 4/3
  (the text's "= 3/4" is a slip for (4/3)Δ1).
- **cos θ** (Definition 18) is taken about the obstacle nearest to qd (the Ω*oi are
  disjoint under Assumption 6): ``qgc``, ``qdc`` are the nearest points of that
  Ω′′oi to qg and qd, ``qdb = qdc + D*·n`` the crossing of the normal line with the
  boundary of Ω*o (``Cr(0)`` of P*r).  Outside Ω*o ``cos θ = 0`` (every term it
  gates vanishes there).
- **Rotation** (3.2.14)/(3.2.15): ``direction = "ccw"`` is (3.2.14): ``−∇Pr⊥`` is the
  outward normal turned by +90°, so qd circulates counter-clockwise, obstacle on
  its left (Fig. 3.7); ``"cw"`` is (3.2.15) (Fig. 3.9).
- **Saturation**: (3.2.13)'s first term is ``2ka‖qd − qg‖`` ≈ 136 m/s at the §3.3
  start.  ``vd = v·(b/‖v‖)·tanh(‖v‖/b)`` — a positive multiple of the thesis's
  ``v``, so every sign argument of §3.2 (3.2.21, 3.2.29, V3 = Pa(qd)) holds, and
  ``‖vd‖ ≤ b`` with ``b = vd_max`` (3 m/s; Fig. 3.8 stays within about −2…3.5 m/s),
  cut to ``¾·v̄r`` for a model with speed bound ``v̄r``: the robot, starting at rest
  while qd runs at ``b``, peaks at ≈ 1.25·``b``, and a robot that cannot keep up
  leaves the virtual circle (the thesis's robot has no bound).
- **Virtual circle barrier**: range ``min(Dv, Ds − R)``; a larger range would put
  the barrier's gradient discontinuity at ``qd``.
- **Time stepping** (the engine holds ``u`` over ``dt``): ``qd`` moves by Heun's
  rule, ``qd_{k+1} = qd_k + ½(vd_k + vd_{k+1})dt`` with ``vd_{k+1} = vd(qd_k +
  vd_k·dt, t_{k+1})`` (the law and its events are evaluated there), and ``v̇d`` is
  ``(vd_{k+1} − vd_k)/dt``: the error ``e = qr − qd`` then evolves exactly as the
  zero-order-hold discretisation of ``ë = −∇Pa − ∇Pr − kė``, whatever qd does.
  The damping term uses the error velocity at the middle of the step,
  ``ė + ½ë·dt``, i.e. the feedback part of (3.2.12) is divided by ``1 + ½k·dt``
  (0.96 at dt = 0.025 s): then ``V1(k+1) − V1(k) = −k‖ė_mid‖²dt + ½Δeᵀ∇²(Pa + Pr)Δe``,
  which is ≤ 0 while the barrier's stiffness stays below ``2k/dt`` — V1 is
  nonincreasing step by step to rounding (damping held from the step's start
  instead lets it rise by ≈ ½k|ė·ë|dt² where ė turns, 6e-5 in the §3.3 start).
  The evaluation point lies up to ``b·dt`` from where qd ends the step, so an
  exit from the repelling region needs ``d ≥ D(t) + b·dt`` (else a one-step
  exit and re-entry follows every arrival).  With ``dt = 0`` (outside a run) qd does
  not move.
- ``u`` is clipped to the model's ``max_accel`` when it has one (the proof assumes
  none); the §3.3 scenarios have none.  The guarantees are the double
  integrator's: a unicycle driven through an acceleration adapter turns before it
  drives and may lag out of the virtual circle.  The robot must start with
  ``d(qr(t0), Ω′o) > Ds`` (qd(t0) outside Ω′′o); the analysis checks it.

Telemetry (each row describes the step's start): stages ``free``, ``circulating``,
``leaving``; ``lyapunov`` is V1 (3.2.16); points ``virtual_goal`` (qd),
``contact_point`` (qdc), ``boundary_point`` (qdb), ``goal_contact`` (qgc), the last
three NaN outside Ω*o; scalars ``vd_x``, ``vd_y``, ``vd_norm``, ``Pa_star``, ``Pa_qd``,
``h1``, ``h2``, ``cos_theta`` (NaN outside Ω*o), ``gamma``, ``D_t``, ``d_qd`` (qd's
clearance to Ω′′o: the contour qd follows is Ω′o grown by ``Ds + d_qd``),
``obstacle`` (index of the obstacle qd is about, NaN outside Ω*o), ``f1_dis`` (the
first term's gate), ``tracking_error`` (‖qr − qd‖) and ``circle_clearance``
(``Ds − R − ‖qr − qd‖``); events ``entered`` (t_in), ``exited`` (t_out),
``attracted`` (t_attr), ``freed`` (t_free).  :func:`obstacle_outlines` gives the
rings of Ω′o, Ω′′o, Ω̄′′o and Ω*o for drawing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sandbox.core.constants import TINY
from sandbox.core.controllers.channels import Channel, CircleAbout, Marker, event, point, scalar
from sandbox.core.controllers.common import clip_norm
from sandbox.core.controllers.registry import ControllerSpec, FieldSpec, MonitorRule
from sandbox.core.controllers.time_varying.geometry import (
    GoalGeometry,
    Prepared,
    obstacle_outlines,
    prepare,
)
from sandbox.core.controllers.time_varying.law import (
    EVENTS,
    Diagnostics,
    Phase,
    barrier,
    evaluate,
    initial_phase,
    pack_phase,
    unpack_phase,
)
from sandbox.core.controllers.time_varying.params import TimeVaryingParams
from sandbox.core.geometry import Shape
from sandbox.core.palette import BROWN, LIME, SKY, VIOLET
from sandbox.core.types import Array, BoolArray, Command, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = [
    "SPEC",
    "TimeVaryingMemory",
    "TimeVaryingParams",
    "field",
    "init",
    "obstacle_outlines",
    "step",
    "vd_bound",
    "virtual_circle",
]

_TINY = TINY


@dataclass(frozen=True)
class TimeVaryingMemory:
    """Per-robot state, every array with the batch axis first (so a batch can be cut
    to some of its robots row by row).

    Attributes:
        qd, vd: the virtual goal and its velocity at the time of the next call.
        phase: its switching memory, ``(N, 11)`` (:func:`~.time_varying_law.pack_phase`).
        stage, scalars, points, events: the :class:`~.time_varying_law.Diagnostics`
            the law found at ``qd`` (reported by the next call).
        goal, goal_value, goal_nearest, goal_normal: the goal and its nearest points on
            each Ω′oi (:class:`~.time_varying_geometry.GoalGeometry`).
        obstacles: Ω′o of this world (shared by the batch).
    """

    qd: Array
    vd: Array
    phase: Array
    stage: npt.NDArray[np.int64]
    scalars: Array
    points: Array
    events: BoolArray
    goal: Array
    goal_value: Array
    goal_nearest: Array
    goal_normal: Array
    obstacles: Prepared

    @classmethod
    def of(
        cls, qd: Array, vd: Array, phase: Phase, diag: Diagnostics, gg: GoalGeometry, ob: Prepared
    ) -> TimeVaryingMemory:
        return cls(
            qd,
            vd,
            pack_phase(phase),
            diag.stage,
            diag.scalars,
            diag.points,
            diag.events,
            gg.goal,
            gg.value,
            gg.nearest,
            gg.normal,
            ob,
        )

    @property
    def diag(self) -> Diagnostics:
        return Diagnostics(self.stage, self.scalars, self.points, self.events)

    @property
    def goal_geometry(self) -> GoalGeometry:
        return GoalGeometry(self.goal, self.goal_value, self.goal_nearest, self.goal_normal)


def _shapes(world: WorldView) -> tuple[Shape, ...]:
    return tuple(world.shapes)


def vd_bound(p: TimeVaryingParams, world: WorldView) -> float:
    """The saturation ``b`` of ``‖vd‖``: ``vd_max``, cut to ``¾`` of the model's speed bound."""
    vbar = world.limits.max_speed
    return p.vd_max if vbar is None else min(p.vd_max, 0.75 * float(vbar))


def _cutoff(p: TimeVaryingParams) -> float:
    return p.Ds + p.D_star + 0.5


def _goal_geometry(prepared: Prepared, goal: Array, cached: GoalGeometry | None) -> GoalGeometry:
    if cached is not None and cached.valid_for(goal) and cached.value.shape[1] == prepared.m:
        return cached
    return GoalGeometry.of(prepared, goal)


def virtual_circle(e: Array, radius: float, p: TimeVaryingParams) -> tuple[Array, Array, Array]:
    """``Pr(qr − qo)`` of (3.2.12) at errors ``e = qr − qd``: value, gradient, clearance.

    Clearance ``c = Ds − R − ‖e‖`` (``+∞`` for ``c ≤ 0``); range ``min(Dv, Ds − R)``;
    gain ``kr``.
    """
    reach = max(p.Ds - radius, _TINY)
    norm = np.sqrt((e * e).sum(axis=1))
    c = reach - norm
    value, slope = barrier(c, min(p.Dv, reach), p.kr)
    unit = e / np.fmax(norm, _TINY)[:, None]
    return np.where(c > 0.0, value, np.inf), -slope[:, None] * unit, c  # ∇c = −e/‖e‖


def init(state: RobotState, world: WorldView, params: TimeVaryingParams) -> TimeVaryingMemory:
    """``qd(t0) = qr(t0)``, ``P*a(t0) = Pa(qd(t0))``; ``vd(t0)`` from (3.2.13)."""
    prepared = prepare(world.static, _shapes(world), params.rf, None)
    qd = np.array(state.position, dtype=float, copy=True)
    gg = GoalGeometry.of(prepared, world.goal)
    e = qd - world.goal
    phase = initial_phase(params.ka * np.einsum("ij,ij->i", e, e))
    dist = prepared.distance(qd, cutoff=_cutoff(params))
    vd, phase, diag = evaluate(
        qd,
        world.t,
        world.goal,
        gg,
        dist,
        world.sensor_range,
        params,
        phase,
        0.0,
        vd_bound(params, world),
    )
    return TimeVaryingMemory.of(qd, vd, phase, diag, gg, prepared)


def step(
    state: RobotState,
    world: WorldView,
    t: float,
    params: TimeVaryingParams,
    memory: TimeVaryingMemory,
) -> tuple[Command, TimeVaryingMemory, Telemetry]:
    """(3.2.12) for the robot; qd advances over ``world.dt`` by (3.2.13) (module doc)."""
    p = params
    q, v = state.position, state.velocity
    qd, vd = memory.qd, memory.vd
    dt = float(world.dt)
    prepared = memory.obstacles
    if not (world.static and prepared.rf == p.rf):
        prepared = prepare(world.static, _shapes(world), p.rf, prepared)
    phase, diag = unpack_phase(memory.phase), memory.diag
    gg = memory.goal_geometry
    if dt > 0.0:
        goal_next = world.goal + world.goal_velocity * dt
        gg = _goal_geometry(prepared, goal_next, gg if world.static else None)
        q_pred = qd + vd * dt
        dist = prepared.distance(q_pred, cutoff=_cutoff(p))
        b = vd_bound(p, world)
        vd_next, phase, diag = evaluate(
            q_pred, t + dt, goal_next, gg, dist, world.sensor_range, p, phase, b * dt, b
        )
        qd_next = qd + 0.5 * (vd + vd_next) * dt
        vd_dot = (vd_next - vd) / dt
    else:
        qd_next, vd_next, vd_dot = qd, vd, np.zeros_like(vd)

    e, ev = q - qd, v - vd
    pr_value, pr_grad, clearance = virtual_circle(e, world.radius, p)
    # (3.2.12), its damping at the step's mid-point velocity error (module doc)
    u = (-2.0 * p.ka * e - pr_grad - p.k * ev) / (1.0 + 0.5 * p.k * dt) + vd_dot
    u = clip_norm(u, world.limits.max_accel)
    V1 = p.ka * (e * e).sum(axis=1) + pr_value + 0.5 * (ev * ev).sum(axis=1)

    old = memory.diag
    telemetry = Telemetry(
        stage=old.stage.copy(),
        stage_names=SPEC.stage_names,
        lyapunov=V1,
        points={
            "virtual_goal": qd.copy(),
            "contact_point": old.point("contact"),
            "boundary_point": old.point("boundary"),
            "goal_contact": old.point("goal_contact"),
        },
        scalars={
            "vd_x": vd[:, 0].copy(),
            "vd_y": vd[:, 1].copy(),
            "vd_norm": np.sqrt((vd * vd).sum(axis=1)),
            **{k: old.scalar(k) for k in ("Pa_star", "h1", "h2", "cos_theta", "D_t")},
            "Pa_qd": old.scalar("Pa"),
            "gamma": old.scalar("gamma"),
            "d_qd": old.scalar("d"),
            "f1_dis": old.scalar("f1_dis"),
            "obstacle": old.scalar("obstacle"),
            "tracking_error": np.sqrt((e * e).sum(axis=1)),
            "circle_clearance": clearance,
        },
        events={name: old.event(name).copy() for name in EVENTS},
        rings={"virtual_goal": np.full(qd.shape[0], params.Ds)},  # the circle of (3.2.12)
    )
    new_memory = TimeVaryingMemory.of(qd_next, vd_next, phase, diag, gg, prepared)
    return Command("accel", u), new_memory, telemetry


def field(params: TimeVaryingParams) -> FieldSpec:
    """``Pa = ka‖q − qg‖²`` (3.3.1), so ``k1 = ka``, and the log barrier (3.2.5) of gain
    ``kr`` and range ``Di``: indicative only — the robot descends ``Pa(qr − qd)``
    toward the virtual goal, and qd's barrier is measured from Ω′′o (the obstacles
    rounded with ``rf`` and grown by ``Ds``), not from the obstacles."""
    return FieldSpec(
        params.ka, params.kr, params.D, {"k1": "ka", "k2": "kr", "D": "D"}, indicative=True
    )


SPEC = ControllerSpec(
    kind="time_varying",
    title="Time-varying control with a virtual goal (Ch. 3)",
    chapter="Ch. 3, §3.2 (3.2.12)–(3.2.13)",
    params=TimeVaryingParams,
    output="accel",
    dims=frozenset({2}),
    stage_names=("free", "circulating", "leaving"),
    init=init,
    step=step,
    description=(
        "A virtual goal qd does the navigating and the robot tracks it inside a virtual "
        "circle of radius Ds (3.2.12). qd descends Pa until it reaches an obstacle's "
        "repelling region (concave corners rounded with rf, grown by Ds), then circulates "
        "along the contour of the slowly growing repulsive potential (3.2.14/3.2.15) until "
        "Pa has dropped below its value at entry and qd faces the goal (cos θ, Definition "
        "18), then leaves along −∇P*r and descends Pa again (3.2.13)."
    ),
    field=field,
    lyapunov="V1 = Pa(qr − qd) + Pr(qr − qo) + ½‖vr − vd‖² (3.2.16)",
    monitors=(MonitorRule("lyapunov", "(3.2.17): V̇1 = −k‖vr − vd‖² ≤ 0"),),
    conditions=("assumption-6", "lemma-3.2.2", "theorem-3.2.1"),
    channels=(
        point("virtual_goal", "virtual goal qd (3.2.13)", VIOLET),
        point("contact_point", "contact point qdc (Definition 18)", SKY),
        point("boundary_point", "boundary point qdb (Definition 18)", LIME),
        point("goal_contact", "goal contact qgc (Definition 18)", BROWN),
        Channel("virtual_goal", "ring", "virtual circle of radius Ds (3.2.12)", VIOLET, "m"),
        scalar("vd_x", "vd, x component (3.2.13)", "m/s"),
        scalar("vd_y", "vd, y component (3.2.13)", "m/s"),
        scalar("vd_norm", "‖vd‖", "m/s"),
        scalar("Pa_star", "Pa at the entry into Ω*o"),
        scalar("h1", "h1 (3.2.14)"),
        scalar("h2", "h2 (3.2.15)"),
        scalar("cos_theta", "cos θ (Definition 18)"),
        scalar("D_t", "growing range D(t) (3.2.14)", "m"),
        scalar("Pa_qd", "Pa(qd)"),
        scalar("gamma", "γ of the circulation (3.2.15)"),
        scalar("d_qd", "clearance of qd to Ω′′o", "m"),
        scalar("f1_dis", "gate of the first term (3.2.13)"),
        scalar("obstacle", "nearest obstacle (NaN outside Ω*o)"),
        scalar("tracking_error", "‖qr − qd‖ to the virtual goal", "m"),
        scalar("circle_clearance", "clearance inside the virtual circle", "m"),
        event("entered", "qd entered Ω*o"),
        event("exited", "qd left Ω*o"),
        event("attracted", "qd faces the goal (cos θ, Definition 18)"),
        event("freed", "qd left along −∇P*r"),
    ),
    overlays=(
        Marker("virtual_goal"),
        CircleAbout("virtual_goal", "virtual_goal"),
        Marker("contact_point"),
        Marker("boundary_point"),
        Marker("goal_contact"),
    ),
)
