"""Whole-document checks of a scenario, each fault with its JSON path.

Two passes, both run by :class:`~sandbox.scenario.models.Scenario`'s validator:

- :func:`check_document` works on the *raw* JSON data, so its faults are
  reported together with the structural (pydantic) ones: non-finite numbers,
  duplicate keys, coordinate lengths against ``dimension`` (the ``view`` centre's
  too), shapes of the wrong dimension, ``bounds.min < bounds.max``, duplicate ids,
  unknown target ids, model dimensions and controller/model compatibility.  It
  tolerates any input.
- :func:`check_scenario` needs a structurally valid scenario: it builds the core
  shapes and rejects robots that start inside or touching an obstacle.

Ids live in three namespaces: obstacle, target and robot ids must each be unique
among their kind (an obstacle and a robot may both be ``r1``).

:class:`~sandbox.scenario.models.Scenario` runs these checks, so this module does not
import it: :func:`check_scenario` reads the scenario through
:class:`~sandbox.scenario.view.ScenarioView` (see that module for the layering).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.robots.models import MODELS
from sandbox.scenario.build import build_obstacle
from sandbox.scenario.faults import Fault, Loc
from sandbox.scenario.formation import check_formation
from sandbox.scenario.limits import MAX_TOTAL_VERTICES
from sandbox.scenario.parts import SHAPE_DIMS
from sandbox.scenario.view import ScenarioView

__all__ = ["TOO_MANY_VERTICES", "JsonObject", "as_tuples", "check_document", "check_scenario"]

#: The start of the fault message for more polygon vertices than the format allows.
TOO_MANY_VERTICES = "too many polygon vertices in all"

_AXES = "xyz"
_SAME_SHAPE = {"circle": "sphere", "sphere": "circle", "rectangle": "box", "box": "rectangle"}


class JsonObject(dict[str, Any]):
    """A decoded JSON object that remembers keys given more than once."""

    duplicate_keys: tuple[str, ...] = ()

    @classmethod
    def from_pairs(cls, pairs: Sequence[tuple[str, Any]]) -> JsonObject:
        """``json.loads(..., object_pairs_hook=JsonObject.from_pairs)``."""
        obj = cls(pairs)
        if len(obj) != len(pairs):
            counts = Counter(k for k, _ in pairs)
            obj.duplicate_keys = tuple(k for k, n in counts.items() if n > 1)
        return obj


def as_tuples(data: Any) -> Any:
    """``data`` with every JSON array turned into a tuple (for pydantic's strict mode).

    Objects become plain dicts (their duplicate keys are reported by
    :func:`check_document` on the original data); other values are kept.
    """
    if isinstance(data, list | tuple):
        return tuple([as_tuples(v) if isinstance(v, _CONTAINERS) else v for v in data])
    if isinstance(data, Mapping):
        return {k: as_tuples(v) if isinstance(v, _CONTAINERS) else v for k, v in data.items()}
    return data


_CONTAINERS = (list, tuple, dict)


def _literal(x: float) -> str:
    return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")


def _walk(data: Any) -> list[Fault]:
    """Non-finite numbers and duplicate keys anywhere (iterative: no depth limit).

    Only containers are pushed (with their location); leaves are checked in place,
    so the walk is one pass over the document.
    """
    faults: list[Fault] = []
    stack: list[tuple[Loc, Any]] = [((), data)]

    def leaf(loc: Loc, key: str | int, value: Any) -> None:
        if type(value) is float and not math.isfinite(value):
            faults.append(Fault((*loc, key), f"must be a finite number (got {_literal(value)})"))

    if type(data) is float and not math.isfinite(data):
        return [Fault((), f"must be a finite number (got {_literal(data)})")]
    while stack:
        loc, node = stack.pop()
        if isinstance(node, dict):
            for key in getattr(node, "duplicate_keys", ()):
                faults.append(Fault((*loc, key), "duplicate key"))
            for k, v in node.items():
                if isinstance(v, dict | list | tuple):
                    stack.append(((*loc, str(k)), v))
                elif type(v) is float:
                    leaf(loc, str(k), v)
        elif isinstance(node, list | tuple):
            for i, v in enumerate(node):
                if isinstance(v, dict | list | tuple):
                    stack.append(((*loc, i), v))
                elif type(v) is float:
                    leaf(loc, i, v)
    return faults


_NUMBER_TYPES = (int, float)


def _is_vector(x: Any) -> bool:
    return isinstance(x, list | tuple) and all(type(c) in _NUMBER_TYPES for c in x)


def _items(data: Mapping[str, Any], key: str) -> list[tuple[int, Mapping[str, Any]]]:
    value = data.get(key)
    if not isinstance(value, list | tuple):
        return []
    return [(i, v) for i, v in enumerate(value) if isinstance(v, dict | Mapping)]


class _Checker:
    """Collects the faults of one raw document."""

    def __init__(self, data: Mapping[str, Any]) -> None:
        self.data = data
        self.faults: list[Fault] = []
        dim = data.get("dimension")
        self.dim: int | None = dim if dim in (2, 3) and not isinstance(dim, bool) else None

    def fault(self, loc: Loc, message: str) -> None:
        self.faults.append(Fault(loc, message))

    def coords(self, loc: Loc, value: Any, n: int | None, what: str = "coordinates") -> bool:
        """Check a vector's length; True when it is a vector of length ``n``."""
        if n is None or not _is_vector(value):
            return False
        if len(value) != n:
            self.fault(loc, f"expected {n} {what}, got {len(value)}")
            return False
        return True

    def points(self, loc: Loc, value: Any, n: int | None) -> None:
        if isinstance(value, list | tuple):
            for j, p in enumerate(value):
                self.coords((*loc, j), p, n)

    def motion(self, loc: Loc, motion: Any, n: int | None) -> None:
        if not isinstance(motion, Mapping):
            return
        self.coords((*loc, "velocity"), motion.get("velocity"), n)
        self.coords((*loc, "direction"), motion.get("direction"), n)
        self.points((*loc, "points"), motion.get("points"), n)

    def unique(self, key: str, what: str) -> set[str]:
        """Report duplicate ids in ``data[key]``; return the set of ids."""
        first: dict[str, int] = {}
        for i, item in _items(self.data, key):
            ident = item.get("id")
            if not isinstance(ident, str):
                continue
            if ident in first:
                self.fault(
                    (key, i, "id"), f"duplicate {what} id {ident!r} (also {key}[{first[ident]}])"
                )
            else:
                first[ident] = i
        return set(first)

    def bounds(self) -> None:
        bounds = self.data.get("bounds")
        if not isinstance(bounds, Mapping):
            return
        lo, hi = bounds.get("min"), bounds.get("max")
        ok_lo = self.coords(("bounds", "min"), lo, self.dim)
        ok_hi = self.coords(("bounds", "max"), hi, self.dim)
        if ok_lo and ok_hi:
            assert lo is not None and hi is not None
            for axis, (a, b) in enumerate(zip(lo, hi, strict=True)):
                if not a < b:
                    self.fault(
                        ("bounds", "max", axis),
                        f"must be > bounds.min[{axis}] ({_AXES[axis]}: max {b} <= min {a})",
                    )

    def view(self) -> None:
        """The optional ``view``: its centre has ``dimension`` coordinates."""
        view = self.data.get("view")
        if isinstance(view, Mapping):
            self.coords(("view", "center"), view.get("center"), self.dim)

    def obstacles(self) -> None:
        total = 0
        for i, obs in _items(self.data, "obstacles"):
            vertices = obs.get("vertices")
            if isinstance(vertices, list | tuple):
                total += len(vertices)
            shape = obs.get("shape")
            n = SHAPE_DIMS.get(shape) if isinstance(shape, str) else None
            if n is None:
                continue
            assert isinstance(shape, str)
            if self.dim is not None and n != self.dim:
                other = _SAME_SHAPE.get(shape)
                hint = f" (use a {other})" if other else ""
                message = f"a {shape} is {n}-D but the scenario is {self.dim}-D{hint}"
                self.fault(("obstacles", i, "shape"), message)
            loc: Loc = ("obstacles", i)
            self.coords((*loc, "center"), obs.get("center"), n)
            self.coords((*loc, "size"), obs.get("size"), n, "sizes")
            self.points((*loc, "vertices"), obs.get("vertices"), 2)
            self.motion((*loc, "motion"), obs.get("motion"), n)
        if total > MAX_TOTAL_VERTICES:
            self.fault(
                ("obstacles",),
                f"{TOO_MANY_VERTICES}: {total}; at most {MAX_TOTAL_VERTICES} are allowed",
            )

    def targets(self) -> None:
        for i, target in _items(self.data, "targets"):
            self.coords(("targets", i, "position"), target.get("position"), self.dim)
            self.motion(("targets", i, "motion"), target.get("motion"), self.dim)

    def robots(self, target_ids: set[str]) -> None:
        for i, robot in _items(self.data, "robots"):
            loc: Loc = ("robots", i)
            target = robot.get("target")
            if isinstance(target, str) and target not in target_ids:
                known = ", ".join(sorted(target_ids)) if target_ids else "none"
                self.fault((*loc, "target"), f"unknown target {target!r} (targets: {known})")
            model = robot.get("model")
            kind = model.get("kind") if isinstance(model, Mapping) else None
            spec = MODELS.get(kind) if isinstance(kind, str) else None
            if spec is None or self.dim is None:
                continue
            model_ok = self.dim in spec.dims
            if not model_ok:
                dims = "/".join(f"{d}-D" for d in sorted(spec.dims))
                self.fault(
                    (*loc, "model", "kind"),
                    f"model {spec.kind!r} is {dims} only but the scenario is {self.dim}-D",
                )
            controller = robot.get("controller")
            ckind = controller.get("kind") if isinstance(controller, Mapping) else None
            cspec = CONTROLLERS.get(ckind) if isinstance(ckind, str) else None
            if cspec is not None:
                why = cspec.incompatibility(spec.kind, frozenset(spec.accepts), self.dim)
                if why:
                    self.fault((*loc, "controller", "kind"), why)
            start = robot.get("start")
            if model_ok and isinstance(start, Mapping):
                self.coords((*loc, "start", "position"), start.get("position"), self.dim)
                if start.get("velocity") is not None:
                    self.coords((*loc, "start", "velocity"), start.get("velocity"), self.dim)


def check_document(data: Any) -> list[Fault]:
    """Faults of the raw scenario ``data`` (any JSON value) that need the whole document."""
    faults = _walk(data)
    if not isinstance(data, Mapping):
        return faults
    checker = _Checker(data)
    if isinstance(data.get("version"), bool):  # JSON true is not the number 1
        checker.fault(("version",), "must be the number 1")
    checker.bounds()
    checker.view()
    checker.obstacles()
    checker.targets()
    checker.unique("obstacles", "obstacle")
    checker.unique("robots", "robot")
    target_ids = checker.unique("targets", "target")
    checker.robots(target_ids)
    return faults + checker.faults


def _clearances(shape: Any, points: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """Signed distances from ``shape`` to ``points``; ``inf`` beyond the bounding box.

    Only points within ``reach`` of the shape's bounding box are measured (a
    numpy comparison for the others), so the cost is one call per obstacle.
    """
    out = np.full(points.shape[0], np.inf)
    if points.shape[0] == 0:
        return out
    lo, hi = (np.asarray(b, dtype=float) for b in shape.bounds())
    near = np.all((points >= lo - reach[:, None]) & (points <= hi + reach[:, None]), axis=1)
    if np.any(near):
        out[near] = np.asarray(shape.distance(points[near]).value, dtype=float)
    return out


def check_scenario(scenario: ScenarioView) -> list[Fault]:
    """Faults of a structurally valid scenario: degenerate shapes, robots in obstacles.

    One distance evaluation per obstacle, over all targets and robots at once.
    """
    faults: list[Fault] = []
    placed = []
    for i, obs in enumerate(scenario.obstacles):
        try:
            shape, _ = build_obstacle(obs).at(0.0)
        except ValueError as exc:
            faults.append(Fault(("obstacles", i), str(exc)))
            continue
        placed.append((obs.id, shape))
    dim = scenario.dimension
    lo = np.asarray(scenario.bounds.min, dtype=float)
    hi = np.asarray(scenario.bounds.max, dtype=float)
    goals = np.asarray([t.position for t in scenario.targets], dtype=float).reshape(-1, dim)
    starts = np.asarray([r.position for r in scenario.robots], dtype=float).reshape(-1, dim)
    radii = np.asarray([r.radius for r in scenario.robots], dtype=float)
    goal_out = np.any((goals < lo) | (goals > hi), axis=1)
    start_out = np.any((starts < lo) | (starts > hi), axis=1)
    goal_in: dict[int, list[str]] = {}
    start_in: dict[int, list[tuple[str, float]]] = {}
    for oid, shape in placed:
        inside = _clearances(shape, goals, np.zeros(len(goals)))
        for k in np.flatnonzero(inside < 0.0):
            goal_in.setdefault(int(k), []).append(oid)
        clearance = _clearances(shape, starts, radii) - radii
        for k in np.flatnonzero(clearance <= 0.0):
            start_in.setdefault(int(k), []).append((oid, float(clearance[k])))
    for i, target in enumerate(scenario.targets):
        loc: Loc = ("targets", i, "position")
        if goal_out[i]:
            faults.append(Fault(loc, f"target {target.id} lies outside bounds"))
        for oid in goal_in.get(i, ()):
            message = f"target {target.id} lies inside obstacle {oid}: no robot can reach it"
            faults.append(Fault(loc, message))
    for i, robot in enumerate(scenario.robots):
        loc = ("robots", i, "start", "position")
        if start_out[i]:
            faults.append(Fault(loc, f"robot {robot.id} starts outside bounds"))
        for oid, clearance in start_in.get(i, ()):
            message = (
                f"robot {robot.id} starts inside or touching obstacle {oid} "
                f"(clearance {clearance:.3g} m)"
            )
            faults.append(Fault(loc, message))
    faults.extend(check_formation(scenario))
    return faults
