"""The theorem conditions of Ch. 3–6 (time-varying, tracking, polar, formation laws).

Registered in :data:`~sandbox.core.analysis.conditions.base.CONDITIONS` on import (after
Ch. 2's); the interpretations are listed in :mod:`sandbox.core.analysis.conditions.base`.
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.analysis.conditions.base import (
    INF,
    ConditionInputs,
    Outcome,
    close_pairs,
    disjoint_repelling,
    fmt,
    register,
)
from sandbox.core.geometry import Shape, stack_distances

__all__: list[str] = []


# -- Chapters 4 and 6: tracking laws damped by ξ around ka -------------------------


@register(
    "lemma-6.3",
    "ξ = 2√ka (critical damping)",
    "Ch. 6, Lemma 3 (6.3.9)",
    reads=("ka", "xi"),
)
def _lemma_6_3(inputs: ConditionInputs) -> Outcome:
    ka, xi = inputs.gain("ka"), inputs.gain("xi")
    crit = 2.0 * math.sqrt(ka)
    rel = (xi - crit) / crit
    holds = abs(rel) <= 0.01
    kind = (
        "critically damped" if holds else ("overdamped" if rel > 0 else "underdamped: oscillates")
    )
    return Outcome(
        holds,
        f"ξ = {fmt(xi)} vs 2√ka = {fmt(crit)} ({rel:+.1%}, {kind}; tolerance 1 %)",
        {"xi": xi, "critical": crit},
    )


# -- Chapter 5 ---------------------------------------------------------------------


@register(
    "eq-5.3.25-1",
    "v̄r ≥ d·ω̄r/2",
    "Ch. 5, Remark 5.3.2 (5.3.25)",
    models=("differential_drive",),
    any_controller=True,
)
def _eq_5325_1(inputs: ConditionInputs) -> Outcome:
    v, w, d = inputs.bound("max_speed"), inputs.bound("max_turn_rate"), inputs.bound("axle_length")
    rhs = d * w / 2.0
    holds = v >= rhs
    return Outcome(
        holds,
        f"v̄r = {fmt(v)} {'≥' if holds else '<'} d·ω̄r/2 = {fmt(d)}·{fmt(w)}/2 = {fmt(rhs)}",
        {"max_speed": v, "rhs": rhs},
    )


@register(
    "eq-5.3.25-2",
    "Ω ≥ (2v̄r + d·ω̄r)/(2r)",
    "Ch. 5, Remark 5.3.2 (5.3.25)",
    models=("differential_drive",),
    any_controller=True,
)
def _eq_5325_2(inputs: ConditionInputs) -> Outcome:
    v, w = inputs.bound("max_speed"), inputs.bound("max_turn_rate")
    d, r, big = (
        inputs.bound("axle_length"),
        inputs.bound("wheel_radius"),
        inputs.bound("max_wheel_speed"),
    )
    rhs = (2.0 * v + d * w) / (2.0 * r)
    holds = big >= rhs
    return Outcome(
        holds,
        f"Ω = {fmt(big)} {'≥' if holds else '<'} (2v̄r + dω̄r)/(2r) = "
        f"(2·{fmt(v)} + {fmt(d)}·{fmt(w)})/(2·{fmt(r)}) = {fmt(rhs)} rad/s",
        {"max_wheel_speed": big, "rhs": rhs},
    )


@register(
    "assumption-10",
    "v̄r ≥ k1·vg and v̄r ≥ k2·voi with k1, k2 > 2",
    "Ch. 5, Assumption 10 (5.2.9)",
)
def _assumption_10(inputs: ConditionInputs) -> Outcome:
    v, vg, vo = inputs.bound("max_speed"), inputs.target_speed, inputs.obstacle_speed
    holds = v > 2.0 * vg and v > 2.0 * vo
    return Outcome(
        holds,
        f"v̄r = {fmt(v)} vs 2·vg = {fmt(2 * vg)} and 2·voi = {fmt(2 * vo)} "
        f"({'both exceeded' if holds else 'not exceeded'})",
        {"max_speed": v, "target_speed": vg, "obstacle_speed": vo},
    )


@register(
    "theorem-5.3.1",
    "D > (v̄r + vg)/ω̄r",
    "Ch. 5, Theorem 5.3.1",
    reads=("D",),
)
def _theorem_531(inputs: ConditionInputs) -> Outcome:
    D, v, w, vg = (
        inputs.gain("D"),
        inputs.bound("max_speed"),
        inputs.bound("max_turn_rate"),
        inputs.target_speed,
    )
    rhs = (v + vg) / w
    holds = rhs < D
    return Outcome(
        holds,
        f"D = {fmt(D)} {'>' if holds else '≤'} (v̄r + vg)/ω̄r = ({fmt(v)} + {fmt(vg)})/{fmt(w)} = {fmt(rhs)}",
        {"D": D, "rhs": rhs},
    )


@register(
    "eq-5.3.5",
    "k ≤ (ω̄r − (v̄r + vg)/D)/π",
    "Ch. 5, (5.3.5)",
    reads=("k", "D"),
)
def _eq_535(inputs: ConditionInputs) -> Outcome:
    k, D = inputs.gain("k"), inputs.gain("D")
    v, w, vg = inputs.bound("max_speed"), inputs.bound("max_turn_rate"), inputs.target_speed
    rhs = (w - (v + vg) / D) / math.pi
    holds = k <= rhs
    return Outcome(
        holds,
        f"k = {fmt(k)} {'≤' if holds else '>'} (ω̄r − (v̄r + vg)/D)/π = {fmt(rhs)}",
        {"k": k, "rhs": rhs},
    )


@register(
    "eq-5.3.20",
    "Do − (ln 3/ko)(v̄r + voi) > 0",
    "Ch. 5, Theorem 5.3.2 (5.3.20)",
    reads=("ko", "Do"),
)
def _eq_5320(inputs: ConditionInputs) -> Outcome:
    ko, Do = inputs.gain("ko"), inputs.gain("Do")
    lhs = Do - math.log(3.0) / ko * (inputs.bound("max_speed") + inputs.obstacle_speed)
    holds = lhs > 0.0
    return Outcome(
        holds, f"Do − (ln 3/ko)(v̄r + voi) = {fmt(lhs)} {'>' if holds else '≤'} 0", {"lhs": lhs}
    )


@register(
    "eq-5.3.21",
    "ko·π + (v̄r + voi)/(Do − (ln 3/ko)(v̄r + voi)) < ω̄r",
    "Ch. 5, Theorem 5.3.2 (5.3.21)",
    reads=("ko", "Do"),
)
def _eq_5321(inputs: ConditionInputs) -> Outcome:
    ko, Do = inputs.gain("ko"), inputs.gain("Do")
    s = inputs.bound("max_speed") + inputs.obstacle_speed
    den = Do - math.log(3.0) / ko * s
    lhs = ko * math.pi + (s / den if den > 0 else INF)
    w = inputs.bound("max_turn_rate")
    holds = lhs < w
    return Outcome(
        holds,
        f"koπ + (v̄r + voi)/(Do − ln3·(v̄r + voi)/ko) = {fmt(lhs)} {'<' if holds else '≥'} ω̄r = {fmt(w)}",
        {"lhs": lhs, "max_turn_rate": w},
    )


# -- Chapters 3 and 4: obstacle separation -----------------------------------------


def _rounded_shapes(inputs: ConditionInputs) -> tuple[Shape, ...]:
    """Ω′o of Definition 14: the obstacles with concave corners rounded by the gain ``rf``."""
    rf = inputs.gain("rf", 0.0)
    if rf <= 0.0 or inputs.dim != 2:
        return inputs.shapes
    from sandbox.core.controllers.time_varying.geometry import round_shape

    return tuple(round_shape(s, rf) for s in inputs.shapes)


@register(
    "assumption-6",
    "h(Ω′oi, Ω′oj) ≥ r + 2R",
    "Ch. 3, Assumption 6",
    reads=("r", "rf"),
)
def _assumption_6(inputs: ConditionInputs) -> Outcome:
    r = inputs.gain("r", 3.0)
    need = r + 2.0 * inputs.radius
    gaps, worst = close_pairs(_rounded_shapes(inputs), need)
    bad = [f"obstacles {i} and {j}: {fmt(g)} m" for i, j, g in gaps if g < need]
    holds = not bad
    note = "" if inputs.has_gain("r") else " (r = 3 m, §3.3: the controller has no gain r)"
    return Outcome(
        holds,
        f"smallest gap between the rounded obstacles Ω′o {fmt(worst)} m "
        f"{'≥' if holds else '<'} r + 2R = {fmt(need)} m{note}"
        + ("" if holds else "; too close: " + ", ".join(bad)),
        {"min_gap": worst, "rhs": need},
    )


@register(
    "lemma-3.2.2",
    "Ω*oi ∩ Ω*oj = ∅, i.e. h(Ω′oi, Ω′oj) > 2(Ds + D*)",
    "Ch. 3, Lemma 3.2.2 (proof)",
    reads=("Ds", "D_star", "rf"),
)
def _lemma_3_2_2(inputs: ConditionInputs) -> Outcome:
    need = 2.0 * (inputs.gain("Ds") + inputs.gain("D_star"))
    gaps, worst = close_pairs(_rounded_shapes(inputs), need)
    bad = [f"obstacles {i} and {j}: {fmt(g)} m" for i, j, g in gaps if not g > need]
    holds = not bad
    return Outcome(
        holds,
        f"smallest gap between the rounded obstacles {fmt(worst)} m {'>' if holds else '≤'} "
        f"2(Ds + D*) = {fmt(need)} m: the regions where the virtual goal circulates and "
        f"leaves {'are disjoint' if holds else 'overlap, so cos θ and the exit test mix obstacles'}"
        + ("" if holds else "; " + ", ".join(bad)),
        {"min_gap": worst, "rhs": need},
    )


@register(
    "theorem-3.2.1",
    "d(qr(t0), Ω′o) > Ds > R",
    "Ch. 3, Theorem 3.2.1 (3.2.18), (3.2.24)",
    reads=("Ds", "rf"),
)
def _theorem_3_2_1(inputs: ConditionInputs) -> Outcome:
    ds, radius = inputs.gain("Ds"), inputs.radius
    shapes = _rounded_shapes(inputs)
    start = np.asarray(inputs.start, dtype=float)[None, :]
    d0 = float(stack_distances(shapes, start).value.min()) if shapes else INF
    holds = d0 > ds > radius
    why = (
        ""
        if holds
        else (
            ": Ds must exceed R for the virtual circle to hold the robot"
            if not ds > radius
            else ": qd(t0) = qr(t0) starts inside Ω′′o, the virtual goal's barrier is infinite"
        )
    )
    return Outcome(
        holds,
        f"start clearance to Ω′o {fmt(d0)} m {'>' if d0 > ds else '≤'} Ds = {fmt(ds)} m, "
        f"R = {fmt(radius)} m{why}",
        {"start_distance": d0, "Ds": ds, "R": radius},
    )


@register(
    "assumption-7",
    "Ω̄oj ∩ Ω̄ok = ∅ for j ≠ k",
    "Ch. 4, Assumption 7",
    reads=("D",),
)
def _assumption_7(inputs: ConditionInputs) -> Outcome:
    D = inputs.gain("D")
    holds, bad, worst = disjoint_repelling(inputs, D)
    return Outcome(
        holds,
        f"smallest gap between obstacles {fmt(worst)} m {'≥' if holds else '<'} 2(D + R) = "
        f"{fmt(2 * (D + inputs.radius))} m" + ("" if holds else "; " + "; ".join(bad)),
        {"min_gap": worst, "rhs": 2 * (D + inputs.radius)},
    )
