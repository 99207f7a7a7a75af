"""The virtual goal's law (3.2.13) and its switching memory, for a batch.

:func:`evaluate` is ``vd(qd, t)``: it first updates the events of the virtual goal
(entry into and exit from the repelling region, the restart of ``D(t)``, the
hysteresis of ``γ1 = γ2``, the stored ``P*a``), then forms the three terms of
(3.2.13) and saturates their sum.  The decisions are listed in
:mod:`sandbox.core.controllers.time_varying.controller`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from sandbox.core.constants import BARRIER_FLOOR, TINY
from sandbox.core.controllers.time_varying.geometry import GoalGeometry
from sandbox.core.controllers.time_varying.params import TimeVaryingParams
from sandbox.core.geometry import Distance
from sandbox.core.types import Array, BoolArray

__all__ = [
    "CIRCULATING",
    "EVENTS",
    "FREE",
    "LEAVING",
    "PHASE_FIELDS",
    "POINTS",
    "SCALARS",
    "Diagnostics",
    "Phase",
    "barrier",
    "blend",
    "dis",
    "evaluate",
    "f1",
    "initial_phase",
    "pack_phase",
    "saturate",
    "unpack_phase",
]

FREE, CIRCULATING, LEAVING = 0, 1, 2
_FLOOR = BARRIER_FLOOR  # clearances floored at this fraction of the range for gradients
_TINY = TINY
_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # (3.2.14)


def f1(s: Array | float, k1: float, k2: float) -> Array:
    """The smooth step (3.2.10): ``0`` for ``s ≤ 0`` (and NaN), ``exp(k1 − 1/(k2·s))`` else.

    ``k2·s`` is floored at ``1e-300``, where the exponential is already 0.
    """
    return np.exp(k1 - 1.0 / np.fmax(k2 * np.asarray(s, dtype=float), 1e-300))


_GL_X, _GL_W = np.polynomial.legendre.leggauss(64)


def _bump_integral(upper: Array, b: float) -> Array:
    """``∫_0^upper f`` with ``f(x) = exp(−1/x + 1/(x − b))`` (3.2.2, ``a = 0``) for
    ``0 ≤ upper ≤ b``, by 64-point Gauss–Legendre (f is smooth, flat at both ends)."""
    half = 0.5 * upper
    x = half[:, None] * (_GL_X + 1.0)  # interior nodes: 0 ≤ x < b
    return half * (np.exp(1.0 / (x - b) - 1.0 / np.fmax(x, 1e-300)) @ _GL_W)


@lru_cache(maxsize=16)
def _bump_total(b: float) -> float:
    return float(_bump_integral(np.array([b]), b)[0])


def dis(gap: Array, sensor_range: float) -> Array:
    """``Rs(1 − g(gap))`` of (3.2.3), ``g`` of (3.2.1) with ``a = 0``, ``b = Rs``.

    The function of :func:`sandbox.core.fields.potentials.saturated_distance`, computed as
    ``Rs·∫_0^gap f / ∫_0^Rs f`` with the quadrature nodes built once (that one
    rebuilds them per call and loses the tiny values near 0 to cancellation).
    """
    rs = float(sensor_range)
    s = np.clip(np.asarray(gap, dtype=float), 0.0, rs)
    part = (s > 0.0) & (s < rs)
    if not part.any():  # 0 inside the region, Rs beyond the sensor range
        return np.where(s > 0.0, rs, 0.0)
    return rs * _bump_integral(s, rs) / _bump_total(rs)


def blend(
    start: Array, end: Array, t_event: Array, ke: Array, t: float, k1: float, k2: float
) -> Array:
    """``start + φ(t)`` with ``φ = A(1 − e^(−ke·f1(t − t_event)))``, ``A = end − start`` (3.2.8).

    Before any event ``start = end`` (``t_event`` is NaN, ``f1(NaN) = 0``).
    """
    return start + (end - start) * (1.0 - np.exp(-ke * f1(t - t_event, k1, k2)))


def _current(
    start: Array, end: Array, t_event: Array, ke: Array, t: float, p: TimeVaryingParams
) -> Array:
    """:func:`blend` at ``t``; ``end`` itself once every event is ``tδ`` old (then
    ``|φ − A| ≤ ε`` by (3.2.11))."""
    if not np.any(t - t_event < p.t_delta):
        return end
    return blend(start, end, t_event, ke, t, p.f1_k1, p.f1_k2)


def rate(amplitude: Array, p: TimeVaryingParams) -> Array:
    """The ``ke`` of (3.2.11): ``ke = ln(|A|/ε)/f1(tδ)`` so ``|φ − A| ≤ ε`` after ``tδ``."""
    a = np.maximum(np.abs(np.asarray(amplitude, dtype=float)), p.epsilon)
    f = max(float(f1(p.t_delta, p.f1_k1, p.f1_k2)), 1e-300)
    return np.minimum(np.log(a / p.epsilon) / f, 1e300)


def barrier(d: Array, D: Array | float, kr: float) -> tuple[Array, Array]:
    """The log barrier (3.2.5)/(3.2.6) and ``dPr/dd`` on clearances ``d`` with range ``D``.

    Both vanish for ``d ≥ D``; ``d`` is floored at ``1e-9·D`` (the value for ``d ≤ 0``
    is then finite: callers that need ``+∞`` there test ``d`` themselves).
    """
    D = np.asarray(D, dtype=float)
    dd = np.clip(d, _FLOOR * D, D)
    return kr * (np.log(D / dd) - 1.0 + dd / D), kr * (1.0 / D - 1.0 / dd)


def saturate(v: Array, bound: float) -> Array:
    """``v·(bound/‖v‖)·tanh(‖v‖/bound)``: direction kept, norm below ``bound``, smooth."""
    s = np.fmax(np.sqrt((v * v).sum(axis=1)), 1e-300)
    return v * (bound * np.tanh(s / bound) / s)[:, None]


@dataclass(frozen=True)
class Phase:
    """The switching memory of the virtual goal (batch axis first).

    Attributes:
        inside: qd ∈ Ω̄′′o(t), the repelling region (since ``t_in``, until ``t_out``).
        attr: the exit condition has held (``t_attr``) and qd has not yet left Ω*o
            (``t_free``): ``γ1 = γ2 → λ1/2``.
        t_D: the restart time ``t0`` of ``D(t)`` (3.2.7); NaN: ``D = Di``.
        pa_from, pa_to, pa_t, pa_ke: ``P*a(t)`` as a blend (3.2.8) from its previous
            value to ``Pa(qd)`` stored at ``pa_t`` (Definition 17).
        g_from, g_to, g_t, g_ke: ``γ1(t) = γ2(t)`` as a blend.
    """

    inside: BoolArray
    attr: BoolArray
    t_D: Array
    pa_from: Array
    pa_to: Array
    pa_t: Array
    pa_ke: Array
    g_from: Array
    g_to: Array
    g_t: Array
    g_ke: Array


PHASE_FIELDS = tuple(Phase.__dataclass_fields__)


def pack_phase(phase: Phase) -> Array:
    """``(N, 11)`` columns in :data:`PHASE_FIELDS` order (booleans as 0/1)."""
    return np.column_stack([getattr(phase, f) for f in PHASE_FIELDS]).astype(float)


def unpack_phase(a: Array) -> Phase:
    """The inverse of :func:`pack_phase`."""
    return Phase(a[:, 0] > 0.5, a[:, 1] > 0.5, *(a[:, i].copy() for i in range(2, a.shape[1])))


def initial_phase(pa0: Array) -> Phase:
    """``P*a(t0) = Pa(qd(t0))`` (Definition 17 (1)), ``γ = 0``, outside every region."""
    n = pa0.shape[0]
    nan, zero = np.full(n, np.nan), np.zeros(n)
    no = np.zeros(n, dtype=bool)
    return Phase(
        no,
        no.copy(),
        nan,
        pa0.copy(),
        pa0.copy(),
        nan.copy(),
        zero,
        zero.copy(),
        zero.copy(),
        nan.copy(),
        zero.copy(),
    )


#: The scalars, points and events of :class:`Diagnostics`, in column order.
SCALARS = ("Pa", "Pa_star", "h1", "h2", "cos_theta", "gamma", "D_t", "d", "f1_dis", "obstacle")
POINTS = ("contact", "boundary", "goal_contact")
EVENTS = ("entered", "exited", "attracted", "freed")


@dataclass(frozen=True)
class Diagnostics:
    """What :func:`evaluate` found at ``(qd, t)``, for telemetry (batch axis first).

    ``stage`` (:data:`FREE`, :data:`CIRCULATING`, :data:`LEAVING`); ``scalars``
    ``(N, 10)`` in :data:`SCALARS` order: ``Pa`` (``Pa(qd)``), ``Pa_star``, ``h1``,
    ``h2``, ``cos_theta`` (NaN outside Ω*o), ``gamma``, ``D_t``, ``d`` (qd's clearance
    to Ω′′o), ``f1_dis`` (the first term's gate), ``obstacle`` (index of the nearest
    obstacle, NaN outside Ω*o); ``points`` ``(N, 3, 2)``: ``contact`` (qdc),
    ``boundary`` (qdb), ``goal_contact`` (qgc) of Definition 18 (NaN outside Ω*o);
    ``events`` ``(N, 4)``: entered / exited / attracted / freed.  Plain arrays, so a
    memory holding them can be sliced by robot.
    """

    stage: npt.NDArray[np.int64]
    scalars: Array
    points: Array
    events: BoolArray

    def scalar(self, name: str) -> Array:
        return self.scalars[:, SCALARS.index(name)]

    def point(self, name: str) -> Array:
        return self.points[:, POINTS.index(name)]

    def event(self, name: str) -> BoolArray:
        return self.events[:, EVENTS.index(name)]


def _cos_theta(
    goal: Array, near: Array, nrm: Array, pg: Array, ng: Array, p: TimeVaryingParams
) -> tuple[Array, Array, Array, Array]:
    """``cos θ`` of Definition 18 with ``qdc``, ``qdb``, ``qgc`` of the nearest obstacle."""
    qgc = pg + p.Ds * ng
    qdc = near + p.Ds * nrm
    qdb = near + (p.Ds + p.D_star) * nrm
    a, b = goal - qgc, goal - qdb
    na, nb = np.sqrt((a * a).sum(axis=1)), np.fmax(np.sqrt((b * b).sum(axis=1)), _TINY)
    c1 = (a * b).sum(axis=1) / (np.fmax(na, _TINY) * nb)
    c2 = (nrm * b).sum(axis=1) / nb
    return c1 * f1(c2, p.f1_k1, p.f1_k2), qdc, qdb, qgc


def evaluate(
    qd: Array,
    t: float,
    goal: Array,
    gg: GoalGeometry,
    dist: Distance,
    sensor_range: float,
    p: TimeVaryingParams,
    phase: Phase,
    slack: float = 0.0,
    bound: float | None = None,
) -> tuple[Array, Phase, Diagnostics]:
    """``vd`` of (3.2.13) at ``(qd, t)`` and the updated :class:`Phase`.

    ``dist`` are qd's distances to Ω′o (radius 0), exact within ``Ds + D*``.  An
    exit from the repelling region needs ``d ≥ D(t) + slack``: the caller evaluates
    the law at a predicted point that may lie up to ``slack`` from where qd ends
    the step.  ``bound`` is the saturation of ``‖vd‖`` (default ``vd_max``).
    """
    n = qd.shape[0]
    k1, k2 = p.f1_k1, p.f1_k2
    if dist.value.shape[1]:
        d_all, normal, nearest = dist.value - p.Ds, dist.normal, dist.nearest
        g_near, g_normal = gg.nearest, gg.normal
    else:  # no obstacle: one infinitely far away
        d_all = np.full((n, 1), np.inf)
        normal = g_normal = np.zeros((n, 1, 2))
        nearest = g_near = np.full((n, 1, 2), np.nan)
    ar = np.arange(n)
    j = d_all.argmin(axis=1)
    d = d_all[ar, j]  # clearance to Ω′′o
    inside, attr, t_D = phase.inside, phase.attr, phase.t_D
    pa_from, pa_to, pa_t, pa_ke = phase.pa_from, phase.pa_to, phase.pa_t, phase.pa_ke
    g_from, g_to, g_t, g_ke = phase.g_from, phase.g_to, phase.g_t, phase.g_ke
    # P*a(t) and γ(t): a jump scheduled now starts from these values, so they hold at t.
    pa_star = _current(pa_from, pa_to, pa_t, pa_ke, t, p)
    gamma = _current(g_from, g_to, g_t, g_ke, t, p)
    e = qd - goal
    pa = p.ka * (e * e).sum(axis=1)  # (3.3.1)
    in_star = d < p.D_star
    # (3.2.7) with t0 the latest restart (NaN: none, D = Di).
    D_now = p.D + p.delta_D * (1.0 - np.exp(-np.fmax(t - t_D, 0.0)))
    D_now[np.isnan(t_D)] = p.D
    no = np.zeros(n, dtype=bool)
    entered = exited = freed = attracted = no
    nan2 = np.full((n, 2), np.nan)
    qdc = qdb = qgc = nan2
    cos_th = np.zeros(n)
    busy = bool(inside.any() or attr.any() or in_star.any())
    if busy:
        t_D = t_D.copy()
        # Entry into / exit from the repelling region Ω̄′′o(t) = {d < D(t)}.
        entered = ~inside & (d < D_now)
        exited = inside & (d >= D_now + slack)
        stored = entered | exited  # Definition 17: P*a stores Pa(qd(t_in)), Pa(qd(t_out))
        if stored.any():
            pa_from = np.where(stored, pa_star, pa_from)
            pa_to = np.where(stored, pa, pa_to)
            pa_t = np.where(stored, t, pa_t)
            pa_ke = np.where(stored, rate(pa - pa_star, p), pa_ke)
        inside = (inside | entered) & ~exited
        freed = attr & ~in_star  # t_free: γ falls back to 0
        drop = freed | (entered & attr)  # a new entry restarts the hysteresis too
        t_D[entered & np.isnan(t_D)] = t
        reset = exited | (~inside & ~in_star)
        t_D[reset] = np.nan
        D_now[reset] = p.D  # a restart at t gives D(t) = Di too
    else:
        t_D = np.full(n, np.nan)
    # The first term's gate f1(Rs(1 − g(d(qd, Ω̄′′o(t))))) of (3.2.13), (3.2.3).
    gap = np.fmax(d - D_now, 0.0)
    rs = float(sensor_range)
    w1 = f1(dis(gap, rs) if math.isfinite(rs) and rs > 0 else gap, k1, k2)
    if busy:
        # qd has reached the region where the first term vanishes: D(t) restarts and
        # grows over it (else ∇Pr(qd, t) = 0 there and qd stalls).
        t_D[~inside & in_star & (w1 <= 0.5) & np.isnan(t_D)] = t
        # Definition 18 about the nearest obstacle (the Ω*oi are disjoint, Assumption 6).
        nrm = normal[ar, j]
        cos_th, qdc, qdb, qgc = _cos_theta(
            goal, nearest[ar, j], nrm, g_near[ar, j], g_normal[ar, j], p
        )
        cos_th = np.where(in_star, cos_th, 0.0)
    h1 = pa - pa_star + p.lambda1 - gamma
    h2 = p.lambda2 - cos_th - gamma
    if busy:
        # t_attr: Pa − P*a + λ1 ≤ λ1/4 and λ2 − cos θ ≤ λ1/4 while circulating, once
        # P*a has settled (t ≥ t_in + tδ).
        q1 = p.lambda1 / 4.0
        settled = ~(t - pa_t < p.t_delta)
        attracted = inside & ~attr & settled & (h1 + gamma <= q1) & (h2 + gamma <= q1)
        jump = drop | attracted
        if jump.any():
            target = np.where(attracted, p.lambda1 / 2.0, 0.0)
            g_from = np.where(jump, gamma, g_from)
            g_to = np.where(jump, target, g_to)
            g_t = np.where(jump, t, g_t)
            g_ke = np.where(jump, rate(target - gamma, p), g_ke)
        attr = (attr & ~drop) | attracted
    # (3.2.13): descend Pa, circulate along the contour of Pr(·, t), or leave along −∇P*r.
    v = (-2.0 * p.ka * w1)[:, None] * e
    if busy:
        s_t = barrier(d_all, D_now[:, None], p.kr)[1]
        s_s = barrier(d_all, p.D_star, p.kr)[1]
        grad_pr = np.einsum("nm,nmk->nk", s_t, normal)
        grad_ps = np.einsum("nm,nmk->nk", s_s, normal)
        perp = grad_pr @ (_J.T if p.direction == "ccw" else -_J.T)
        w = f1(np.concatenate([h1, h2, -h1, -h2]), k1, k2).reshape(4, n)
        v = v - (w[0] + w[1])[:, None] * perp - (w[2] * w[3])[:, None] * grad_ps
    vd = saturate(v, p.vd_max if bound is None else bound)
    stage = np.where(attr, LEAVING, np.where(inside, CIRCULATING, FREE)).astype(np.int64)
    near = in_star[:, None]
    diag = Diagnostics(
        stage=stage,
        scalars=np.column_stack(
            [
                pa,
                pa_star,
                h1,
                h2,
                np.where(in_star, cos_th, np.nan),
                gamma,
                D_now,
                d,
                w1,
                np.where(in_star, j.astype(float), np.nan),
            ]
        ),
        points=np.stack([np.where(near, x, np.nan) for x in (qdc, qdb, qgc)], axis=1),
        events=np.column_stack([entered, exited, attracted, freed]),
    )
    new_phase = Phase(inside, attr, t_D, pa_from, pa_to, pa_t, pa_ke, g_from, g_to, g_t, g_ke)
    return vd, new_phase, diag
