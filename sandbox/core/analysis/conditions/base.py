"""Theorem-condition checker: which of the thesis's sufficient conditions hold here.

Each :class:`Condition` is data: an ``id`` (``lemma-2.3.1-1``), the ``statement``
as the thesis writes it, the ``source``, which robot ``models`` it concerns, the
gains it ``reads`` and whether it reads the controller's field (``uses_field``),
and ``evaluate(inputs) -> Outcome`` (``holds`` plus a ``detail`` with the numbers).
:data:`CONDITIONS` is the registry of evaluators; :func:`register` adds one.  Which
conditions apply to a controller is the controller's own declaration
(``ControllerSpec.conditions``); a controller that does not list a condition is not
concerned by it, and a condition registered with ``any_controller`` is one of the
robot model alone (e.g. the wheel-speed feasibility (5.3.25)).
:func:`check_conditions` evaluates every applicable one for one robot, in registry
order.

Conditions do not vanish: :func:`register` raises ``ValueError`` when a gain the
condition reads is not in the params model of a registered controller that lists
it (or it reads the field of one that descends none), and the package's import
raises when a controller lists an id nobody registered (:func:`check_registry`;
the rules are in :mod:`~sandbox.core.analysis.conditions.declared`).  So renaming
a gain or a condition fails at import instead of dropping a theorem from
``analyze``.

This module is the mechanism and the shared geometry (:func:`shape_gap`,
:func:`safety_degree` of :mod:`~sandbox.core.analysis.conditions.safety`); the
conditions themselves live in :mod:`~sandbox.core.analysis.conditions.ch2` (Ch. 2) and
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
from pydantic import BaseModel

from sandbox.core.analysis.conditions.declared import (
    declaration_faults,
    params_gains,
    unknown_conditions,
)
from sandbox.core.analysis.conditions.safety import safety_degree
from sandbox.core.analysis.field import PotentialField, controller_spec, field_gains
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
    "check_registry",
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
            (lets a condition call the controller's own helpers, and gives the
            derived gains, e.g. the formation law's ``xi`` property).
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

    def _gain(self, name: str) -> Any:
        value = self.gains.get(name)
        params = self.params
        if value is None and isinstance(params, BaseModel) and name in params_gains(type(params)):
            value = getattr(params, name)  # a derived gain (a property)
        return value

    def has_gain(self, name: str) -> bool:
        """Whether gain ``name`` has a value (in ``gains``, else on ``params``)."""
        return self._gain(name) is not None

    def gain(self, name: str, default: float | None = None) -> float:
        """Gain ``name`` (``default`` when absent; ``KeyError`` when neither)."""
        value = self._gain(name)
        if value is None:
            value = default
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
        reads: every gain it reads with ``inputs.gain`` (e.g. Lemma 3 reads ``ka``
            and ``xi``); each is a gain of every controller it applies to, which
            :func:`register` checks.
        uses_field: it reads ``inputs.field`` (``k1``, ``k2``, ``D`` of the
            controller's field); every controller it applies to descends one.
        evaluate: ``(inputs) -> Outcome``.
    """

    id: str
    statement: str
    source: str
    evaluate: Callable[[ConditionInputs], Outcome]
    models: frozenset[str] | None = None
    reads: tuple[str, ...] = ()
    uses_field: bool = False
    any_controller: bool = False

    def applies(self, inputs: ConditionInputs) -> bool:
        """Declared by the controller (or ``any_controller``), for this model.

        Inputs built by hand may lack a gain it reads: it does not apply to them.
        For a registered controller that cannot happen (its params model has
        every gain, :func:`register` checked).
        """
        if not (self.any_controller or self.id in inputs.declared):
            return False
        if self.models is not None and inputs.model_kind not in self.models:
            return False
        return all(inputs.has_gain(g) for g in self.reads)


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
    reads: Iterable[str] = (),
    uses_field: bool = False,
    models: Iterable[str] | None = None,
    any_controller: bool = False,
) -> Callable[[Callable[[ConditionInputs], Outcome]], Callable[[ConditionInputs], Outcome]]:
    """Decorator adding ``evaluate`` to :data:`CONDITIONS` under ``id``.

    Raises ``ValueError`` (at import of the condition's module) when ``id`` is
    taken, or when the declaration does not fit the registered controllers it
    applies to: a gain in ``reads`` missing from one's params model, a field read
    from one that descends none, an unknown model kind
    (:func:`~sandbox.core.analysis.conditions.declared.declaration_faults`).
    """
    read = tuple(reads)
    kinds = None if models is None else frozenset(models)

    def deco(fn: Callable[[ConditionInputs], Outcome]) -> Callable[[ConditionInputs], Outcome]:
        if id in CONDITIONS:
            raise ValueError(f"condition {id!r} is already registered")
        faults = declaration_faults(
            id, read, uses_field=uses_field, models=kinds, any_controller=any_controller
        )
        if faults:
            raise ValueError(f"condition {id!r} ({source}): " + "; ".join(faults))
        CONDITIONS[id] = Condition(
            id=id,
            statement=statement,
            source=source,
            evaluate=fn,
            models=kinds,
            reads=read,
            uses_field=uses_field,
            any_controller=any_controller,
        )
        return fn

    return deco


def check_registry() -> None:
    """Raise ``ValueError`` when a registered controller lists an unregistered condition.

    Run once every condition module is imported (by the package's ``__init__``).
    """
    faults = unknown_conditions(CONDITIONS)
    if faults:
        raise ValueError("; ".join(faults))


def applicable_conditions(inputs: ConditionInputs) -> list[Condition]:
    """The registered conditions that apply to ``inputs``, in registry order."""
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
