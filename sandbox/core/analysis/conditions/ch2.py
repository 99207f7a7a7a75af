"""The theorem conditions of Ch. 2 (standard law and switching controller).

Registered in :data:`~sandbox.core.analysis.conditions.base.CONDITIONS` on import; the
interpretations (``Fa``, ``Fr``, ``P̄a``, ``P̄r``, ``τ``, sensor range) are listed in
:mod:`sandbox.core.analysis.conditions.base`.  The field quantities (``k1``, ``k2``,
``D``) are those of ``inputs.field``, i.e. of
:func:`~sandbox.core.analysis.field.field_gains` (declared ``uses_field``); the gains
read by name are declared in ``reads``.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.analysis.conditions.base import (
    INF,
    ConditionInputs,
    Outcome,
    disjoint_repelling,
    fmt,
    register,
    safety_degree,
)
from sandbox.core.controllers.switching.params import SwitchingParams, delta_bound
from sandbox.core.geometry import Circle, Sphere

__all__: list[str] = []


def _start_energy(inputs: ConditionInputs) -> float:
    """``V(t0) = P(q0) + ½‖v0‖²`` (``+∞`` for a start inside an obstacle)."""
    if "V0" not in inputs._cache:
        p0 = float(inputs.field.potential(np.asarray(inputs.start, float)[None, :])[0])
        v0 = (
            np.zeros(inputs.dim)
            if inputs.start_velocity is None
            else np.asarray(inputs.start_velocity)
        )
        inputs._cache["V0"] = p0 + 0.5 * float(v0 @ v0)
    return float(inputs._cache["V0"])


def _corner_offsets(inputs: ConditionInputs) -> np.ndarray:
    """``(2^dim, dim)``: the corners of the bounds minus the goal."""
    lo, hi = inputs.bounds
    mesh = np.meshgrid(*[[lo[k], hi[k]] for k in range(inputs.dim)])
    return np.array(mesh).reshape(inputs.dim, -1).T - inputs.goal


def _fa(inputs: ConditionInputs) -> float:
    """``Fa = max ‖∇Pa‖ = 2k1·max_corner ‖c − qg‖`` over the bounds."""
    return 2.0 * inputs.field.k1 * float(np.max(np.linalg.norm(_corner_offsets(inputs), axis=1)))


def _pa_bar(inputs: ConditionInputs) -> float:
    """``P̄a = max Pa = k1·max_corner ‖c − qg‖²`` over the bounds."""
    return inputs.field.k1 * float(np.max(np.sum(_corner_offsets(inputs) ** 2, axis=1)))


def _barrier_inverse(level: float, k2: float, D: float) -> float:
    """The clearance ``d`` in ``(0, D]`` with ``k2(ln(D/d) − (D − d)/D) = level``."""
    if level <= 0.0:
        return D
    if not math.isfinite(level):
        return 0.0

    # Pr is decreasing in d; bisect on u = ln(d/D) ∈ [−700, 0] so that tiny
    # clearances neither underflow nor divide by zero.
    def pr(u: float) -> float:
        return k2 * (-u - (1.0 - math.exp(u)))

    lo, hi = -700.0, 0.0
    if pr(lo) <= level:
        return 0.0  # not reached above e^-700·D: the robot may come arbitrarily close
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if pr(mid) > level:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12:
            break
    return D * math.exp(hi)


def _fr(inputs: ConditionInputs) -> tuple[float, float]:
    """``(Fr, d_min)`` for the region ``{V ≤ V(t0)}``."""
    k2, D = inputs.field.k2, inputs.field.D
    if not inputs.shapes:
        return 0.0, INF
    d_min = _barrier_inverse(_start_energy(inputs), k2, D)
    if d_min <= 0.0:
        return INF, 0.0
    return k2 * (1.0 / d_min - 1.0 / D), d_min


@register(
    "lemma-2.3.1-1",
    "(ka+ξ)·v̄ < ā",
    "Ch. 2, Lemma 2.3.1 (1)",
    reads=("ka", "xi"),
)
def _lemma_231_1(inputs: ConditionInputs) -> Outcome:
    ka, xi = inputs.gain("ka"), inputs.gain("xi")
    vbar, abar = inputs.bound("max_speed"), inputs.bound("max_accel")
    lhs = (ka + xi) * vbar
    holds = lhs < abar if math.isfinite(lhs) else False
    return Outcome(
        holds,
        f"(ka+ξ)·v̄ = ({fmt(ka)}+{fmt(xi)})·{fmt(vbar)} = {fmt(lhs)} "
        f"{'<' if holds else '≥'} ā = {fmt(abar)}",
        {"lhs": lhs, "max_accel": abar, "max_speed": vbar},
    )


@register(
    "lemma-2.3.1-2",
    "Fa + Fr ≤ min(ξv̄, ā − ξv̄)",
    "Ch. 2, Lemma 2.3.1 (2)",
    reads=("xi",),
    uses_field=True,
)
def _lemma_231_2(inputs: ConditionInputs) -> Outcome:
    xi = inputs.gain("xi")
    vbar, abar = inputs.bound("max_speed"), inputs.bound("max_accel")
    fa = _fa(inputs)
    fr, d_min = _fr(inputs)
    rhs = min(xi * vbar, abar - xi * vbar) if math.isfinite(vbar) else -INF
    holds = fa + fr <= rhs
    return Outcome(
        holds,
        f"Fa = {fmt(fa)} (max ‖∇Pa‖ over the bounds), Fr = {fmt(fr)} (max ‖∇Pr‖ where "
        f"V ≤ V(t0) = {fmt(_start_energy(inputs))}: clearance ≥ {fmt(d_min)} m); "
        f"Fa + Fr = {fmt(fa + fr)} {'≤' if holds else '>'} min(ξv̄, ā − ξv̄) = {fmt(rhs)}",
        {"Fa": fa, "Fr": fr, "rhs": rhs, "d_min": d_min},
    )


@register(
    "remark-2.3.2-3",
    "P̄r > P̄a + ½v̄²",
    "Ch. 2, Remark 2.3.2 (3)",
    uses_field=True,
)
def _remark_232_3(inputs: ConditionInputs) -> Outcome:
    vbar = inputs.bound("max_speed")
    pa_bar = _pa_bar(inputs)
    pr_bar = INF if inputs.pr_cap is None else float(inputs.pr_cap)
    rhs = pa_bar + 0.5 * vbar * vbar
    holds = pr_bar > rhs
    what = "the log barrier is unbounded" if inputs.pr_cap is None else "capped repulsion"
    return Outcome(
        holds,
        f"P̄r = {fmt(pr_bar)} ({what}) {'>' if holds else '≤'} P̄a + ½v̄² = "
        f"{fmt(pa_bar)} + {fmt(0.5 * vbar * vbar)} = {fmt(rhs)} (P̄a: max Pa over the bounds)",
        {"Pr_bar": pr_bar, "Pa_bar": pa_bar, "rhs": rhs},
    )


def _delta_bound(inputs: ConditionInputs) -> float:
    """The right side of (2.3.4), from the controller's own :func:`delta_bound`.

    Without a parameter object the gains are put in one unvalidated (only ``γ``,
    ``ka``, ``ξ``, ``ε`` are read), so a condition can be checked for gains the
    controller itself would reject.
    """
    params = inputs.params
    if not isinstance(params, SwitchingParams):
        g = inputs.gain
        params = SwitchingParams.model_construct(
            gamma=g("gamma"), ka=g("ka"), xi=g("xi"), epsilon=g("epsilon")
        )
    return float(delta_bound(params, inputs.model.get("max_speed")))


@register(
    "eq-2.3.4",
    "δ < √(λmin(Q)/λmax(Q))·min(ε, v̄), Q = [[1, γ], [γ, ka + γξ]]",
    "Ch. 2, (2.3.4)",
    reads=("delta", "gamma", "ka", "xi", "epsilon"),
)
def _eq_234(inputs: ConditionInputs) -> Outcome:
    delta = inputs.gain("delta")
    bound = _delta_bound(inputs)
    holds = delta < bound
    return Outcome(
        holds,
        f"δ = {fmt(delta)} {'<' if holds else '≥'} bound {fmt(bound)} "
        f"(γ = {fmt(inputs.gain('gamma'))}, ka = {fmt(inputs.gain('ka'))}, "
        f"ξ = {fmt(inputs.gain('xi'))}, ε = {fmt(inputs.gain('epsilon'))}, "
        f"v̄ = {fmt(inputs.bound('max_speed'))})",
        {"delta": delta, "bound": bound},
    )


@register(
    "lemma-2.3.2",
    "D ≤ 0.5τ",
    "Ch. 2, Lemma 2.3.2",
    uses_field=True,
)
def _lemma_232(inputs: ConditionInputs) -> Outcome:
    D = inputs.field.D
    if "tau" not in inputs._cache:
        inputs._cache["tau"] = safety_degree(inputs.field, np.asarray(inputs.start, float))
    tau = float(inputs._cache["tau"])
    holds = 0.5 * tau >= D
    return Outcome(
        holds,
        f"D = {fmt(D)} {'≤' if holds else '>'} 0.5τ = {fmt(0.5 * tau)}; τ = {fmt(tau)} m is "
        "the largest clearance a path from the start to the goal can keep (Definition 3)",
        {"D": D, "tau": tau},
    )


@register(
    "remark-2.2.1",
    "only disjoint round obstacles (Ω̄oi ∩ Ω̄oj = ∅) ⇒ no local minima",
    "Ch. 2, Remark 2.2.1",
    uses_field=True,
)
def _remark_221(inputs: ConditionInputs) -> Outcome:
    D = inputs.field.D
    not_round = [
        f"{i} ({type(s).__name__.lower()})"
        for i, s in enumerate(inputs.shapes)
        if not isinstance(s, Circle | Sphere)
    ]
    disjoint, bad, worst = disjoint_repelling(inputs, D)
    holds = not not_round and disjoint
    parts = []
    if not_round:
        parts.append("not round: obstacles " + ", ".join(not_round))
    parts.extend(bad)
    detail = (
        f"all {len(inputs.shapes)} obstacles are circles/spheres with disjoint repelling regions: "
        "every stationary point is a saddle"
        if holds
        else "; ".join(parts) + " (local minima are possible, not certain)"
    )
    return Outcome(holds, detail, {"non_round": float(len(not_round)), "min_gap": worst})


@register(
    "sensor-range",
    "D + R ≤ Rs",
    "Ch. 2, §2.1 and §2.4 (Rs = D + R: repulsion switches on at sensor range)",
    uses_field=True,
)
def _sensor_range(inputs: ConditionInputs) -> Outcome:
    D, R = inputs.field.D, inputs.radius
    rs = inputs.bound("sensor_range")
    reach = D + R
    holds = reach <= rs * (1.0 + 1e-12)
    tail = (
        "the robot senses every repelling region"
        if holds
        else "repulsion would switch on beyond the sensor range: the robot cannot see "
        "the obstacles whose barrier it needs at clearance up to D"
    )
    return Outcome(
        holds,
        f"D + R = {fmt(D)} + {fmt(R)} = {fmt(reach)} m {'≤' if holds else '>'} Rs = {fmt(rs)} m "
        f"(repulsion is active below clearance D, i.e. centre distance D + R; Rs is a centre "
        f"distance): {tail}",
        {"reach": reach, "sensor_range": rs},
    )
