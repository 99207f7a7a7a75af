"""Theorem-condition checker: which of the thesis's sufficient conditions hold here.

Each :class:`Condition` is data: an ``id`` (``lemma-2.3.1-1``), the ``statement``
as the thesis writes it, the ``source``, which controllers and robot models it
``applies_to``, which gains it ``needs``, and ``evaluate(inputs) -> Outcome``
(``holds`` plus a ``detail`` with the numbers).  :data:`CONDITIONS` is the registry;
:func:`register` adds one (a later controller issue adds its own there), and
:func:`check_conditions` evaluates every applicable one for one robot.

Interpretations (where the thesis leaves a quantity open):

- ``Fa = max ‖∇Pa‖`` over the workspace bounds (a box: at a corner), i.e.
  ``2k1·max_corner ‖c − qg‖``.
- ``Fr = max ‖∇Pr‖`` over the region the robot can reach.  Along the standard law
  ``V = P + ½‖v‖²`` does not increase, so the robot stays in ``{V ≤ V(t0)}``
  where each ``Pri ≤ V(t0)``: its clearance stays above ``d_min`` with
  ``Pr(d_min) = V(t0)``, and ``Fr = k2(1/d_min − 1/D)``.  (Where repelling
  regions overlap two gradients can add; this bound is per obstacle.)
- ``P̄a = max Pa`` over the bounds; ``P̄r``, the repulsive potential's upper bound,
  is ``+∞`` for the log barrier (2.1.5) unless the inputs give a finite cap.
- ``τ`` (Definition 3) is the *safety degree* of the best collision-free path from
  the robot's start to its goal: the largest clearance (obstacle distance minus
  the robot radius) that a path can keep throughout, computed as a widest path on
  a grid (cell ≤ ``D/4``; the result is accurate to about one cell).
- ``ā``/``v̄`` of ``None`` (no bound) count as ``+∞``.
- Lemma 3 of Ch. 6 assumes ``∇Pa = (ξ/2)β`` with ``∂β/∂s = (ξ/2)I`` (digest):
  for ``Pa = (ka/2)‖s‖²`` that is ``ξ = 2√ka``, checked to 1 % (a larger ``ξ`` is
  overdamped: still non-oscillating, but not the lemma's hypothesis).
- Assumption 6 (Ch. 3) reads the "Hausdorff distance" of two obstacles as the
  distance between the sets (their gap), and uses the gain ``r`` (3 m, §3.3, when
  the controller has none).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from itertools import combinations
from typing import Any

import numpy as np

from sandbox.core.analysis.field import PotentialField
from sandbox.core.geometry import Box, Circle, Shape, Sphere
from sandbox.core.types import Array

__all__ = [
    "CONDITIONS",
    "Condition",
    "ConditionInputs",
    "ConditionResult",
    "Outcome",
    "applicable_conditions",
    "check_conditions",
    "register",
    "safety_degree",
    "shape_gap",
]

INF = math.inf


def _fmt(x: float | None) -> str:
    if x is None:
        return "none"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    return f"{x:.4g}"


@dataclass(frozen=True)
class ConditionInputs:
    """What the conditions may look at, for one robot.

    Attributes:
        controller: the robot's controller kind.
        gains: its gains by thesis name (``k1``, ``xi``, ``ka``, …).
        model_kind: the robot model kind.
        model: the model parameters (``radius``, ``max_speed``, ``max_accel``,
            ``max_turn_rate``, ``wheel_radius``, ``axle_length``,
            ``max_wheel_speed``, …); ``None`` is "no bound".
        shapes: the obstacles at ``t = 0``.
        bounds: ``(lo, hi)`` of the workspace.
        goal: ``(dim,)`` the robot's target at ``t = 0``.
        start: ``(dim,)`` start position; ``start_velocity`` its velocity.
        target_speed, obstacle_speed: the largest target and obstacle speeds over
            the run (0 when static).
        params: the controller's parameter object, when the caller has one
            (lets a condition call the controller's own helpers).
        pr_cap: a finite upper bound ``P̄r`` of the repulsive potential, if the
            field is capped; ``None`` for the log barrier (``P̄r = +∞``).
    """

    controller: str
    gains: Mapping[str, Any]
    model_kind: str
    model: Mapping[str, Any]
    shapes: tuple[Shape, ...]
    bounds: tuple[Array, Array]
    goal: Array
    start: Array
    start_velocity: Array | None = None
    target_speed: float = 0.0
    obstacle_speed: float = 0.0
    params: Any = None
    pr_cap: float | None = None
    _cache: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def dim(self) -> int:
        return int(np.asarray(self.goal).shape[0])

    def gain(self, name: str, default: float | None = None) -> float:
        value = self.gains.get(name, default)
        if value is None:
            raise KeyError(name)
        return float(value)

    def bound(self, name: str) -> float:
        """A model bound, ``+∞`` when ``None`` or absent."""
        value = self.model.get(name)
        return INF if value is None else float(value)

    @property
    def radius(self) -> float:
        return float(self.model.get("radius") or 0.0)

    @cached_property
    def field(self) -> PotentialField:
        """The Ch. 2 field with this robot's ``k1``, ``k2``, ``D`` and radius."""
        return PotentialField(
            self.shapes,
            np.asarray(self.goal, dtype=float),
            self.gain("k1", 1.0),
            self.gain("k2", 100.0),
            self.gain("D", 1.5),
            self.radius,
            (np.asarray(self.bounds[0], float), np.asarray(self.bounds[1], float)),
        )


@dataclass(frozen=True)
class Outcome:
    """What :attr:`Condition.evaluate` returns."""

    holds: bool
    detail: str
    values: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Condition:
    """One sufficient condition of the thesis.

    Attributes:
        id: stable id (``lemma-2.3.1-1``), used in the JSON output.
        statement: the inequality as the thesis writes it.
        source: where (``"Ch. 2, Lemma 2.3.1 (1)"``).
        applies_to: controller kinds it is a condition of; ``None``: any.
        models: robot model kinds it concerns; ``None``: any.
        needs: gains that must be present (e.g. Lemma 3 needs ``ka`` and ``xi``).
        evaluate: ``(inputs) -> Outcome``.
    """

    id: str
    statement: str
    source: str
    evaluate: Callable[[ConditionInputs], Outcome]
    applies_to: frozenset[str] | None = None
    models: frozenset[str] | None = None
    needs: tuple[str, ...] = ()

    def applies(self, inputs: ConditionInputs) -> bool:
        if self.applies_to is not None and inputs.controller not in self.applies_to:
            return False
        if self.models is not None and inputs.model_kind not in self.models:
            return False
        return all(inputs.gains.get(g) is not None for g in self.needs)


@dataclass(frozen=True)
class ConditionResult:
    """One evaluated condition (the ``conditions[]`` entries of ``analyze --json``)."""

    id: str
    statement: str
    source: str
    holds: bool
    detail: str
    values: Mapping[str, float]

    def to_json(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "statement": self.statement,
            "holds": bool(self.holds),
            "detail": self.detail,
            "source": self.source,
            "values": {k: (None if not math.isfinite(v) else v) for k, v in self.values.items()},
        }


CONDITIONS: dict[str, Condition] = {}


def register(
    id: str,
    statement: str,
    source: str,
    *,
    applies_to: Iterable[str] | None = None,
    models: Iterable[str] | None = None,
    needs: Iterable[str] = (),
) -> Callable[[Callable[[ConditionInputs], Outcome]], Callable[[ConditionInputs], Outcome]]:
    """Decorator adding ``evaluate`` to :data:`CONDITIONS` under ``id``."""

    def deco(fn: Callable[[ConditionInputs], Outcome]) -> Callable[[ConditionInputs], Outcome]:
        if id in CONDITIONS:
            raise ValueError(f"condition {id!r} is already registered")
        CONDITIONS[id] = Condition(
            id=id,
            statement=statement,
            source=source,
            evaluate=fn,
            applies_to=None if applies_to is None else frozenset(applies_to),
            models=None if models is None else frozenset(models),
            needs=tuple(needs),
        )
        return fn

    return deco


def applicable_conditions(inputs: ConditionInputs) -> list[Condition]:
    return [c for c in CONDITIONS.values() if c.applies(inputs)]


def check_conditions(
    inputs: ConditionInputs, ids: Iterable[str] | None = None
) -> list[ConditionResult]:
    """Evaluate the applicable conditions (or exactly ``ids``) in registry order."""
    chosen = [CONDITIONS[i] for i in ids] if ids is not None else applicable_conditions(inputs)
    out = []
    for c in chosen:
        o = c.evaluate(inputs)
        out.append(
            ConditionResult(c.id, c.statement, c.source, bool(o.holds), o.detail, dict(o.values))
        )
    return out


# -- geometry helpers ------------------------------------------------------------


def shape_gap(a: Shape, b: Shape) -> float:
    """Distance between two obstacles (0 when they touch or overlap).

    Exact for circle/sphere pairs, boxes and sphere–box; other 2-D pairs through
    shapely (circles as 256-gons, within ``1e-4·r``).
    """
    if isinstance(a, Circle | Sphere) and isinstance(b, Circle | Sphere):
        ca, cb = np.asarray(a.center, float), np.asarray(b.center, float)
        return max(0.0, float(np.linalg.norm(ca - cb)) - a.radius - b.radius)
    if isinstance(a, Box) and isinstance(b, Box):
        (la, ha), (lb, hb) = a.bounds(), b.bounds()
        gap = np.maximum(0.0, np.maximum(la - hb, lb - ha))
        return float(np.linalg.norm(gap))
    if isinstance(a, Sphere | Box) and isinstance(b, Sphere | Box):
        if isinstance(a, Sphere) and isinstance(b, Box):
            s, box = a, b
        elif isinstance(a, Box) and isinstance(b, Sphere):
            s, box = b, a
        else:  # pragma: no cover - the cases above cover Sphere | Box pairs
            raise TypeError((a, b))
        d = float(box.distance(np.asarray(s.center, float)[None, :]).value[0])
        return max(0.0, d - s.radius)
    return float(a.to_shapely().distance(b.to_shapely()))


def _pair_gaps(shapes: tuple[Shape, ...]) -> list[tuple[int, int, float]]:
    return [(i, j, shape_gap(shapes[i], shapes[j])) for i, j in combinations(range(len(shapes)), 2)]


def safety_degree(field: PotentialField, start: Array, *, resolution: int | None = None) -> float:
    """``τ`` of Definition 3 from ``start`` to the goal, as a widest path on a grid.

    The value of a path is the smallest robot clearance along it; ``τ`` is the
    largest value over paths (0 when the goal cannot be reached).  Grid: cells of
    at most ``D/4`` (at most 256 per axis in 2-D, 64 in 3-D), face and diagonal
    neighbours in 2-D, face neighbours in 3-D.
    """
    dim = field.dim
    lo, hi = field.bounds
    cap = 256 if dim == 2 else 64
    if resolution is None:
        cells = np.ceil((hi - lo) / (field.D / 4.0)).astype(int) + 1
        res = [int(np.clip(c, 16, cap)) for c in cells]
    else:
        res = [int(resolution)] * dim
    axes, pts = field.grid(res)
    shape = tuple(len(a) for a in axes)
    if field.shapes:
        from sandbox.core.geometry import stack_distances

        clear = stack_distances(field.shapes, pts).value.min(axis=1) - field.radius
    else:
        clear = np.full(pts.shape[0], INF)
    c = np.minimum(clear, float(np.linalg.norm(hi - lo))).reshape(shape)

    def cell(p: Array) -> tuple[int, ...]:
        return tuple(
            int(
                np.clip(np.rint((p[k] - lo[k]) / (hi[k] - lo[k]) * (shape[k] - 1)), 0, shape[k] - 1)
            )
            for k in range(dim)
        )

    s_cell, g_cell = cell(np.asarray(start, float)), cell(np.asarray(field.goal, float))
    # The endpoints' own clearances are exact, not cell samples.
    c_start = float(field.clearance(np.asarray(start, float)[None, :])[0])
    c_goal = float(field.clearance(np.asarray(field.goal, float)[None, :])[0])
    w = np.full(shape, -INF)
    w[s_cell] = min(c[s_cell], c_start)
    offsets: list[tuple[int, ...]]
    if dim == 2:
        offsets = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)]
    else:
        offsets = [tuple(int(k == a) * s for k in range(dim)) for a in range(dim) for s in (-1, 1)]
    for _ in range(int(np.prod(shape))):
        best = np.full(shape, -INF)
        for off in offsets:
            src = tuple(slice(max(0, -o), n - max(0, o)) for o, n in zip(off, shape, strict=True))
            dst = tuple(slice(max(0, o), n - max(0, -o)) for o, n in zip(off, shape, strict=True))
            np.maximum(best[dst], w[src], out=best[dst])
        new = np.maximum(w, np.minimum(best, c))
        if np.array_equal(new, w):
            break
        w = new
    tau = float(w[g_cell])
    if not math.isfinite(tau):
        return 0.0
    return max(0.0, min(tau, c_start, c_goal))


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


def _fa(inputs: ConditionInputs) -> float:
    lo, hi = inputs.bounds
    corners = (
        np.array(np.meshgrid(*[[lo[k], hi[k]] for k in range(inputs.dim)]))
        .reshape(inputs.dim, -1)
        .T
    )
    return 2.0 * inputs.gain("k1") * float(np.max(np.linalg.norm(corners - inputs.goal, axis=1)))


def _pa_bar(inputs: ConditionInputs) -> float:
    lo, hi = inputs.bounds
    corners = (
        np.array(np.meshgrid(*[[lo[k], hi[k]] for k in range(inputs.dim)]))
        .reshape(inputs.dim, -1)
        .T
    )
    return inputs.gain("k1") * float(np.max(np.sum((corners - inputs.goal) ** 2, axis=1)))


def _barrier_inverse(level: float, k2: float, D: float) -> float:
    """The clearance ``d`` in ``(0, D]`` with ``k2(ln(D/d) − (D − d)/D) = level``."""
    if level <= 0.0:
        return D
    if not math.isfinite(level):
        return 0.0
    lo, hi = 0.0, D
    # Pr is decreasing in d; bisect in log space for the tiny clearances.
    lo = D * 1e-300
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if k2 * (math.log(D / mid) - (D - mid) / D) > level:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1.0 + 1e-12:
            break
    return hi


def _fr(inputs: ConditionInputs) -> tuple[float, float]:
    """``(Fr, d_min)`` for the region ``{V ≤ V(t0)}``."""
    k2, D = inputs.gain("k2"), inputs.gain("D")
    if not inputs.shapes:
        return 0.0, INF
    d_min = _barrier_inverse(_start_energy(inputs), k2, D)
    if d_min <= 0.0:
        return INF, 0.0
    return k2 * (1.0 / d_min - 1.0 / D), d_min


# -- Chapter 2 -------------------------------------------------------------------

_CH2 = ("pfm", "switching")


@register(
    "lemma-2.3.1-1",
    "(ka+ξ)·v̄ < ā",
    "Ch. 2, Lemma 2.3.1 (1)",
    applies_to=("switching",),
    needs=("ka", "xi"),
)
def _lemma_231_1(inputs: ConditionInputs) -> Outcome:
    ka, xi = inputs.gain("ka"), inputs.gain("xi")
    vbar, abar = inputs.bound("max_speed"), inputs.bound("max_accel")
    lhs = (ka + xi) * vbar
    holds = lhs < abar if math.isfinite(lhs) else False
    return Outcome(
        holds,
        f"(ka+ξ)·v̄ = ({_fmt(ka)}+{_fmt(xi)})·{_fmt(vbar)} = {_fmt(lhs)} "
        f"{'<' if holds else '≥'} ā = {_fmt(abar)}",
        {"lhs": lhs, "max_accel": abar, "max_speed": vbar},
    )


@register(
    "lemma-2.3.1-2",
    "Fa + Fr ≤ min(ξv̄, ā − ξv̄)",
    "Ch. 2, Lemma 2.3.1 (2)",
    applies_to=_CH2,
    needs=("k1", "k2", "D", "xi"),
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
        f"Fa = {_fmt(fa)} (max ‖∇Pa‖ over the bounds), Fr = {_fmt(fr)} (max ‖∇Pr‖ where "
        f"V ≤ V(t0) = {_fmt(_start_energy(inputs))}: clearance ≥ {_fmt(d_min)} m); "
        f"Fa + Fr = {_fmt(fa + fr)} {'≤' if holds else '>'} min(ξv̄, ā − ξv̄) = {_fmt(rhs)}",
        {"Fa": fa, "Fr": fr, "rhs": rhs, "d_min": d_min},
    )


@register(
    "remark-2.3.2-3",
    "P̄r > P̄a + ½v̄²",
    "Ch. 2, Remark 2.3.2 (3)",
    applies_to=_CH2,
    needs=("k1",),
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
        f"P̄r = {_fmt(pr_bar)} ({what}) {'>' if holds else '≤'} P̄a + ½v̄² = "
        f"{_fmt(pa_bar)} + {_fmt(0.5 * vbar * vbar)} = {_fmt(rhs)} (P̄a: max Pa over the bounds)",
        {"Pr_bar": pr_bar, "Pa_bar": pa_bar, "rhs": rhs},
    )


def _delta_bound(inputs: ConditionInputs) -> float:
    vmax = inputs.model.get("max_speed")
    params = inputs.params
    if params is not None:
        try:
            from sandbox.core.controllers import switching

            return float(switching.delta_bound(params, vmax))
        except (ImportError, AttributeError, TypeError):
            pass
    g, ka, xi, eps = (inputs.gain(n) for n in ("gamma", "ka", "xi", "epsilon"))
    lam = np.linalg.eigvalsh(np.array([[1.0, g], [g, ka + g * xi]]))
    vbar = INF if vmax is None else float(vmax)
    return float(np.sqrt(lam[0] / lam[1]) * min(eps, vbar))


@register(
    "eq-2.3.4",
    "δ < √(λmin(Q)/λmax(Q))·min(ε, v̄), Q = [[1, γ], [γ, ka + γξ]]",
    "Ch. 2, (2.3.4)",
    applies_to=("switching",),
    needs=("delta", "gamma", "ka", "xi", "epsilon"),
)
def _eq_234(inputs: ConditionInputs) -> Outcome:
    delta = inputs.gain("delta")
    bound = _delta_bound(inputs)
    holds = delta < bound
    return Outcome(
        holds,
        f"δ = {_fmt(delta)} {'<' if holds else '≥'} bound {_fmt(bound)} "
        f"(γ = {_fmt(inputs.gain('gamma'))}, ka = {_fmt(inputs.gain('ka'))}, "
        f"ξ = {_fmt(inputs.gain('xi'))}, ε = {_fmt(inputs.gain('epsilon'))}, "
        f"v̄ = {_fmt(inputs.bound('max_speed'))})",
        {"delta": delta, "bound": bound},
    )


@register(
    "lemma-2.3.2",
    "D ≤ 0.5τ",
    "Ch. 2, Lemma 2.3.2",
    applies_to=("switching",),
    needs=("D",),
)
def _lemma_232(inputs: ConditionInputs) -> Outcome:
    D = inputs.gain("D")
    if "tau" not in inputs._cache:
        inputs._cache["tau"] = safety_degree(inputs.field, np.asarray(inputs.start, float))
    tau = float(inputs._cache["tau"])
    holds = 0.5 * tau >= D
    return Outcome(
        holds,
        f"D = {_fmt(D)} {'≤' if holds else '>'} 0.5τ = {_fmt(0.5 * tau)}; τ = {_fmt(tau)} m is "
        "the largest clearance a path from the start to the goal can keep (Definition 3)",
        {"D": D, "tau": tau},
    )


def _disjoint_repelling(inputs: ConditionInputs, D: float) -> tuple[bool, list[str], float]:
    need = 2.0 * (D + inputs.radius)
    bad = []
    worst = INF
    for i, j, gap in _pair_gaps(inputs.shapes):
        worst = min(worst, gap)
        if gap < need:
            bad.append(f"obstacles {i} and {j}: gap {_fmt(gap)} m < 2(D + R) = {_fmt(need)} m")
    return not bad, bad, worst


@register(
    "remark-2.2.1",
    "only disjoint round obstacles (Ω̄oi ∩ Ω̄oj = ∅) ⇒ no local minima",
    "Ch. 2, Remark 2.2.1",
    applies_to=_CH2,
    needs=("D",),
)
def _remark_221(inputs: ConditionInputs) -> Outcome:
    D = inputs.gain("D")
    not_round = [
        f"{i} ({type(s).__name__.lower()})"
        for i, s in enumerate(inputs.shapes)
        if not isinstance(s, Circle | Sphere)
    ]
    disjoint, bad, worst = _disjoint_repelling(inputs, D)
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


# -- Chapters 4 and 6: tracking laws damped by ξ around ka -------------------------


@register(
    "lemma-6.3",
    "ξ = 2√ka (critical damping)",
    "Ch. 6, Lemma 3 (6.3.9)",
    applies_to=("tracking", "formation"),
    needs=("ka", "xi"),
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
        f"ξ = {_fmt(xi)} vs 2√ka = {_fmt(crit)} ({rel:+.1%}, {kind}; tolerance 1 %)",
        {"xi": xi, "critical": crit},
    )


# -- Chapter 5 ---------------------------------------------------------------------


@register(
    "eq-5.3.25-1",
    "v̄r ≥ d·ω̄r/2",
    "Ch. 5, Remark 5.3.2 (5.3.25)",
    models=("differential_drive",),
)
def _eq_5325_1(inputs: ConditionInputs) -> Outcome:
    v, w, d = inputs.bound("max_speed"), inputs.bound("max_turn_rate"), inputs.bound("axle_length")
    rhs = d * w / 2.0
    holds = v >= rhs
    return Outcome(
        holds,
        f"v̄r = {_fmt(v)} {'≥' if holds else '<'} d·ω̄r/2 = {_fmt(d)}·{_fmt(w)}/2 = {_fmt(rhs)}",
        {"max_speed": v, "rhs": rhs},
    )


@register(
    "eq-5.3.25-2",
    "Ω ≥ (2v̄r + d·ω̄r)/(2r)",
    "Ch. 5, Remark 5.3.2 (5.3.25)",
    models=("differential_drive",),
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
        f"Ω = {_fmt(big)} {'≥' if holds else '<'} (2v̄r + dω̄r)/(2r) = "
        f"(2·{_fmt(v)} + {_fmt(d)}·{_fmt(w)})/(2·{_fmt(r)}) = {_fmt(rhs)} rad/s",
        {"max_wheel_speed": big, "rhs": rhs},
    )


@register(
    "assumption-10",
    "v̄r ≥ k1·vg and v̄r ≥ k2·voi with k1, k2 > 2",
    "Ch. 5, Assumption 10 (5.2.9)",
    applies_to=("polar",),
)
def _assumption_10(inputs: ConditionInputs) -> Outcome:
    v, vg, vo = inputs.bound("max_speed"), inputs.target_speed, inputs.obstacle_speed
    holds = v > 2.0 * vg and v > 2.0 * vo
    return Outcome(
        holds,
        f"v̄r = {_fmt(v)} vs 2·vg = {_fmt(2 * vg)} and 2·voi = {_fmt(2 * vo)} "
        f"({'both exceeded' if holds else 'not exceeded'})",
        {"max_speed": v, "target_speed": vg, "obstacle_speed": vo},
    )


@register(
    "theorem-5.3.1",
    "D > (v̄r + vg)/ω̄r",
    "Ch. 5, Theorem 5.3.1",
    applies_to=("polar",),
    needs=("D",),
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
        f"D = {_fmt(D)} {'>' if holds else '≤'} (v̄r + vg)/ω̄r = ({_fmt(v)} + {_fmt(vg)})/{_fmt(w)} = {_fmt(rhs)}",
        {"D": D, "rhs": rhs},
    )


@register(
    "eq-5.3.5",
    "k ≤ (ω̄r − (v̄r + vg)/D)/π",
    "Ch. 5, (5.3.5)",
    applies_to=("polar",),
    needs=("k", "D"),
)
def _eq_535(inputs: ConditionInputs) -> Outcome:
    k, D = inputs.gain("k"), inputs.gain("D")
    v, w, vg = inputs.bound("max_speed"), inputs.bound("max_turn_rate"), inputs.target_speed
    rhs = (w - (v + vg) / D) / math.pi
    holds = k <= rhs
    return Outcome(
        holds,
        f"k = {_fmt(k)} {'≤' if holds else '>'} (ω̄r − (v̄r + vg)/D)/π = {_fmt(rhs)}",
        {"k": k, "rhs": rhs},
    )


@register(
    "eq-5.3.20",
    "Do − (ln 3/ko)(v̄r + voi) > 0",
    "Ch. 5, Theorem 5.3.2 (5.3.20)",
    applies_to=("polar",),
    needs=("ko", "Do"),
)
def _eq_5320(inputs: ConditionInputs) -> Outcome:
    ko, Do = inputs.gain("ko"), inputs.gain("Do")
    lhs = Do - math.log(3.0) / ko * (inputs.bound("max_speed") + inputs.obstacle_speed)
    holds = lhs > 0.0
    return Outcome(
        holds, f"Do − (ln 3/ko)(v̄r + voi) = {_fmt(lhs)} {'>' if holds else '≤'} 0", {"lhs": lhs}
    )


@register(
    "eq-5.3.21",
    "ko·π + (v̄r + voi)/(Do − (ln 3/ko)(v̄r + voi)) < ω̄r",
    "Ch. 5, Theorem 5.3.2 (5.3.21)",
    applies_to=("polar",),
    needs=("ko", "Do"),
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
        f"koπ + (v̄r + voi)/(Do − ln3·(v̄r + voi)/ko) = {_fmt(lhs)} {'<' if holds else '≥'} ω̄r = {_fmt(w)}",
        {"lhs": lhs, "max_turn_rate": w},
    )


# -- Chapters 3 and 4: obstacle separation -----------------------------------------


@register(
    "assumption-6",
    "h(Ω′oi, Ω′oj) ≥ r + 2R",
    "Ch. 3, Assumption 6",
    applies_to=("time_varying",),
)
def _assumption_6(inputs: ConditionInputs) -> Outcome:
    r = inputs.gain("r", 3.0)
    need = r + 2.0 * inputs.radius
    gaps = _pair_gaps(inputs.shapes)
    bad = [f"obstacles {i} and {j}: {_fmt(g)} m" for i, j, g in gaps if g < need]
    worst = min((g for _, _, g in gaps), default=INF)
    holds = not bad
    note = "" if "r" in inputs.gains else " (r = 3 m, §3.3: the controller has no gain r)"
    return Outcome(
        holds,
        f"smallest gap between obstacles {_fmt(worst)} m {'≥' if holds else '<'} r + 2R = {_fmt(need)} m{note}"
        + ("" if holds else "; too close: " + ", ".join(bad)),
        {"min_gap": worst, "rhs": need},
    )


@register(
    "assumption-7",
    "Ω̄oj ∩ Ω̄ok = ∅ for j ≠ k",
    "Ch. 4, Assumption 7",
    applies_to=("tracking",),
    needs=("D",),
)
def _assumption_7(inputs: ConditionInputs) -> Outcome:
    D = inputs.gain("D")
    holds, bad, worst = _disjoint_repelling(inputs, D)
    return Outcome(
        holds,
        f"smallest gap between obstacles {_fmt(worst)} m {'≥' if holds else '<'} 2(D + R) = "
        f"{_fmt(2 * (D + inputs.radius))} m" + ("" if holds else "; " + "; ".join(bad)),
        {"min_gap": worst, "rhs": 2 * (D + inputs.radius)},
    )
