"""Theorem-condition checker: which of the thesis's sufficient conditions hold here.

Each :class:`Condition` is data: an ``id`` (``lemma-2.3.1-1``), the ``statement``
as the thesis writes it, the ``source``, which robot ``models`` it concerns, which
gains it ``needs``, and ``evaluate(inputs) -> Outcome`` (``holds`` plus a
``detail`` with the numbers).  :data:`CONDITIONS` is the registry of evaluators;
:func:`register` adds one.  Which conditions apply to a controller is the
controller's own declaration (``ControllerSpec.conditions``); a condition
registered with ``any_controller`` is one of the robot model alone (e.g. the
wheel-speed feasibility (5.3.25)).  :func:`check_conditions` evaluates every
applicable one for one robot, in registry order.

This module is the mechanism and the shared geometry (:func:`shape_gap`,
:func:`safety_degree`); the conditions themselves live in
:mod:`~sandbox.core.analysis.conditions.ch2` (Ch. 2) and
:mod:`~sandbox.core.analysis.conditions.ch3_6` (Ch. 3–6), imported (hence
registered, in that order) by the package's ``__init__``.  The field a condition sees
(``inputs.field``) is the controller's own (:func:`~sandbox.core.analysis.field.field_gains`).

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
- ``sensor-range``: repulsion is active for clearance ``d = dist − R < D``, i.e.
  centre distances below ``D + R``; the sensor range ``Rs`` is a centre distance
  (the digest: with ``R = 0.5``, ``Di = 1.5``, ``Rs = 2`` "repulsion switches on
  exactly at sensor range"), so the robot senses every repelling region iff
  ``D + R ≤ Rs``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from sandbox.core.analysis.field import PAIR_BLOCK, PotentialField, controller_spec, field_gains
from sandbox.core.analysis.gaps import close_pairs, shape_gap
from sandbox.core.geometry import Shape
from sandbox.core.types import Array

__all__ = [
    "CONDITIONS",
    "Condition",
    "ConditionInputs",
    "ConditionResult",
    "Outcome",
    "applicable_conditions",
    "check_conditions",
    "close_pairs",
    "disjoint_repelling",
    "fmt",
    "register",
    "safety_degree",
    "shape_gap",
]

INF = math.inf


def fmt(x: float | None) -> str:
    """A number for a condition's detail: 4 significant digits, ``∞``, ``none``."""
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
    def declared(self) -> frozenset[str]:
        """The condition ids the controller's spec declares (``ControllerSpec.conditions``)."""
        spec = controller_spec(self.params, self.controller)
        return frozenset(spec.conditions) if spec is not None else frozenset()

    @cached_property
    def field(self) -> PotentialField:
        """The Ch. 2 field with this robot's radius and the gains of :func:`field_gains`."""
        gains, _ = field_gains(
            self.params if self.params is not None else self.gains, self.controller
        )
        return PotentialField(
            self.shapes,
            np.asarray(self.goal, dtype=float),
            gains["k1"],
            gains["k2"],
            gains["D"],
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
        models: robot model kinds it concerns; ``None``: any.
        any_controller: a condition of the robot model, whatever drives it;
            otherwise it applies to the controllers whose spec names it.
        needs: gains that must be present (e.g. Lemma 3 needs ``ka`` and ``xi``).
        evaluate: ``(inputs) -> Outcome``.
    """

    id: str
    statement: str
    source: str
    evaluate: Callable[[ConditionInputs], Outcome]
    models: frozenset[str] | None = None
    needs: tuple[str, ...] = ()
    any_controller: bool = False

    def applies(self, inputs: ConditionInputs) -> bool:
        if not (self.any_controller or self.id in inputs.declared):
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
    models: Iterable[str] | None = None,
    needs: Iterable[str] = (),
    any_controller: bool = False,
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
            models=None if models is None else frozenset(models),
            needs=tuple(needs),
            any_controller=any_controller,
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
    clear = np.full(pts.shape[0], INF)
    if field.shapes:  # exact at every distance (no cutoff), a bounded block of rows at a time
        rows = max(1, PAIR_BLOCK // len(field.shapes))
        for a in range(0, pts.shape[0], rows):
            d = field.packed.distance(pts[a : a + rows]).value
            clear[a : a + rows] = d.min(axis=1) - field.radius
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


def disjoint_repelling(inputs: ConditionInputs, D: float) -> tuple[bool, list[str], float]:
    """Whether every two repelling regions are disjoint (gap ≥ ``2(D + R)``).

    Returns ``(disjoint, the offending pairs described, the smallest gap)``.
    """
    need = 2.0 * (D + inputs.radius)
    close, worst = close_pairs(inputs.shapes, need)
    bad = [
        f"obstacles {i} and {j}: gap {fmt(gap)} m < 2(D + R) = {fmt(need)} m"
        for i, j, gap in close
        if gap < need
    ]
    return not bad, bad, worst
