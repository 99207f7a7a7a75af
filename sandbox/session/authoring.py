"""Scenario authoring as pure edits of the scenario document (format v1 JSON data).

The scenario *document* is the JSON data of the file the sandbox loaded (what the
author wrote, defaults left out), edited in place of the file.  It is the single
source of truth of a tab: every change made in the browser — a click, a field, a
drag that ended, a gain, a controller — is one of these edits, and the running
:class:`~sandbox.sim.engine.Setup` is derived from the result
(:mod:`sandbox.session.document`).  Every function here takes a document and returns
a new one (the argument is never changed, and what is not changed is shared);
none of them validates: the caller runs the result through
:func:`sandbox.scenario.validate_scenario`, exactly as ``reactive-sandbox validate``
does, and refuses it with the faults' JSON paths when it is invalid.

- :func:`add_obstacle` (circle, rectangle, sphere, box at a clicked point, sized
  from the scene bounds), :func:`add_polygon` (clicked vertices), :func:`add_robot`,
  :func:`add_target`, :func:`delete` (any item of a list);
- :func:`set_fields` (exact values of one item), :func:`set_robot_model` (keeps
  the parameters and start fields the new model also has), :func:`set_robot_controller`;
- the direct manipulations: :func:`translate_obstacle`, :func:`move_obstacle_to`,
  :func:`move_target` and :func:`move_robot_start` (drags: a motion's waypoints and
  samples are absolute and stay), :func:`set_gains` and :func:`set_controllers`.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np

from sandbox.core.controllers import CONTROLLERS
from sandbox.scenario import Scenario, build_shape
from sandbox.scenario.kinds import MODEL_CLASSES, START_CLASSES
from sandbox.scenario.parts import SHAPE_DIMS

__all__ = [
    "ADDABLE",
    "Doc",
    "ItemKind",
    "add_obstacle",
    "add_polygon",
    "add_robot",
    "add_target",
    "default_size",
    "delete",
    "fresh_id",
    "index_of",
    "item_label",
    "items",
    "move_obstacle_to",
    "move_robot_start",
    "move_target",
    "nice",
    "placeable",
    "set_controllers",
    "set_fields",
    "set_gains",
    "set_robot_controller",
    "set_robot_model",
    "translate_obstacle",
]

Doc = dict[str, Any]
#: A point: a sequence of coordinates or an array.
Point = Sequence[float] | np.ndarray
#: The lists of a scenario document an author adds to and deletes from.
ItemKind = Literal["obstacles", "targets", "robots"]
#: What a click in the scene can place, besides the shapes of :data:`SHAPE_DIMS`.
ADDABLE = ("robot", "target")
#: Positions are written with this many decimals (0.1 mm): readable files.
DECIMALS = 4


def _r(x: float) -> float:
    v = round(float(x), DECIMALS)
    return 0.0 if v == 0 else v


def _point(p: Point, dim: int) -> list[float]:
    return [_r(v) for v in list(p)[:dim]]


def nice(x: float) -> float:
    """``x`` rounded down to 1, 2 or 5 × a power of ten (a default size)."""
    if x <= 0 or not math.isfinite(x):
        return 1.0
    e = math.floor(math.log10(x))
    m = x / 10**e
    return float((5 if m >= 5 else 2 if m >= 2 else 1) * 10**e)


def _span(doc: Mapping[str, Any]) -> float:
    lo, hi = doc["bounds"]["min"], doc["bounds"]["max"]
    return float(max(h - lo_ for lo_, h in zip(lo, hi, strict=False)))


def default_size(doc: Mapping[str, Any]) -> float:
    """A new obstacle's radius (and half a rectangle's width): a 20th of the scene."""
    return nice(_span(doc) / 20.0)


def placeable(dim: int) -> list[str]:
    """What the *Add* dropdown offers in a ``dim``-D scenario: shapes, then robot and target."""
    return [s for s, d in SHAPE_DIMS.items() if d == dim] + list(ADDABLE)


def items(doc: Mapping[str, Any], kind: ItemKind) -> list[dict[str, Any]]:
    return list(doc.get(kind, []))


def item_label(kind: ItemKind, item: Mapping[str, Any]) -> str:
    """``obstacle cup (polygon)``, ``target goal``, ``robot r1``: the *Object* dropdown."""
    name = {"obstacles": "obstacle", "targets": "target", "robots": "robot"}[kind]
    shape = f" ({item['shape']})" if kind == "obstacles" and "shape" in item else ""
    return f"{name} {item.get('id', '?')}{shape}"


def fresh_id(doc: Mapping[str, Any], kind: ItemKind, stem: str) -> str:
    """``stem1``, ``stem2``, … : the first not taken by an item of ``kind``."""
    taken = {str(x.get("id")) for x in doc.get(kind, [])}
    n = 1
    while f"{stem}{n}" in taken:
        n += 1
    return f"{stem}{n}"


def _with(doc: Mapping[str, Any], kind: ItemKind, new: list[dict[str, Any]]) -> Doc:
    """``doc`` with its list ``kind`` replaced by ``new`` (a fresh list).

    The other entries are shared with ``doc``: a document is never changed in place
    (every edit copies what it changes), so a gain typed at frame rate does not copy
    every obstacle of the scene.
    """
    out = dict(doc)
    out[kind] = new
    return out


def add_obstacle(doc: Mapping[str, Any], shape: str, at: Point) -> Doc:
    """The document with a ``shape`` obstacle centred at ``at`` (a default size).

    ``shape`` is one of :data:`~sandbox.scenario.parts.SHAPE_DIMS` other than
    ``polygon`` (see :func:`add_polygon`); ``KeyError`` for an unknown one.
    """
    dim = int(doc["dimension"])
    if shape not in SHAPE_DIMS or shape == "polygon":
        raise KeyError(f"cannot place a {shape!r} by one click")
    r = default_size(doc)
    item: dict[str, Any] = {"id": fresh_id(doc, "obstacles", shape), "shape": shape}
    item["center"] = _point(at, dim)
    if shape in ("circle", "sphere"):
        item["radius"] = r
    elif shape == "rectangle":
        item["size"], item["angle"] = [2 * r, r], 0.0
    else:
        item["size"] = [2 * r] * 3
    return _with(doc, "obstacles", [*copy.deepcopy(items(doc, "obstacles")), item])


def add_polygon(doc: Mapping[str, Any], vertices: Sequence[Point]) -> Doc:
    """The document with a polygon of the clicked ``vertices`` (in order)."""
    item = {
        "id": fresh_id(doc, "obstacles", "polygon"),
        "shape": "polygon",
        "vertices": [_point(v, 2) for v in vertices],
    }
    return _with(doc, "obstacles", [*copy.deepcopy(items(doc, "obstacles")), item])


def add_target(doc: Mapping[str, Any], at: Point) -> Doc:
    item = {"id": fresh_id(doc, "targets", "goal"), "position": _point(at, int(doc["dimension"]))}
    return _with(doc, "targets", [*copy.deepcopy(items(doc, "targets")), item])


def add_robot(doc: Mapping[str, Any], at: Point, like: int | None = None) -> Doc:
    """The document with a robot starting at ``at``.

    It copies robot ``like`` (or the first robot): model, controller and target, its
    start state but for the position.  In a scenario without robots it is a point
    mass with the standard law (2.1.6) going to the first target.
    """
    dim = int(doc["dimension"])
    robots = copy.deepcopy(items(doc, "robots"))
    if robots:
        template = copy.deepcopy(
            robots[like if like is not None and 0 <= like < len(robots) else 0]
        )
        start = dict(template.get("start", {}))
    else:
        r = nice(_span(doc) / 90.0)
        targets = items(doc, "targets")
        template = {
            "model": {"kind": "double_integrator", "radius": r, "sensor_range": 4 * r},
            "target": str(targets[0]["id"]) if targets else "goal",
            "controller": {"kind": "pfm"},
        }
        start = {}
    start["position"] = _point(at, dim)
    template.pop("id", None)
    item = {"id": fresh_id(doc, "robots", "r"), **template, "start": start}
    out = _with(doc, "robots", [*robots, item])
    return out


def delete(doc: Mapping[str, Any], kind: ItemKind, index: int) -> Doc:
    """The document without item ``index`` of ``kind`` (``IndexError`` if none)."""
    old = items(doc, kind)
    if not 0 <= index < len(old):
        raise IndexError(f"no {kind[:-1]} {index}")
    return _with(doc, kind, copy.deepcopy(old[:index] + old[index + 1 :]))


def set_fields(
    doc: Mapping[str, Any], kind: ItemKind, index: int, fields: Mapping[str, Any]
) -> Doc:
    """Item ``index`` of ``kind`` with ``fields`` set (dotted keys reach inside:
    ``start.position``, ``model.radius``); a value ``None`` removes the key."""
    new = copy.deepcopy(items(doc, kind))
    if not 0 <= index < len(new):
        raise IndexError(f"no {kind[:-1]} {index}")
    for key, value in fields.items():
        node = new[index]
        *head, last = key.split(".")
        for part in head:
            node = node.setdefault(part, {})
        if value is None:
            node.pop(last, None)
        else:
            node[last] = copy.deepcopy(value)
    return _with(doc, kind, new)


def set_robot_model(doc: Mapping[str, Any], index: int, kind: str) -> Doc:
    """Robot ``index`` with model ``kind``: the parameters and start fields the new
    model also has are kept (``KeyError`` for an unknown kind)."""
    model_cls, start_cls = MODEL_CLASSES[kind], START_CLASSES[kind]
    robot = items(doc, "robots")[index]
    model = {"kind": kind}
    model.update({k: v for k, v in robot.get("model", {}).items()
                  if k != "kind" and k in model_cls.model_fields})  # fmt: skip
    start = {k: v for k, v in robot.get("start", {}).items() if k in start_cls.model_fields}
    return set_fields(doc, "robots", index, {"model": model, "start": start})


def set_robot_controller(doc: Mapping[str, Any], index: int, kind: str) -> Doc:
    """Robot ``index`` driven by controller ``kind`` with its default gains."""
    if kind not in CONTROLLERS:
        raise KeyError(f"unknown controller {kind!r}")
    return set_fields(doc, "robots", index, {"controller": {"kind": kind}})


def _translate(item: dict[str, Any], delta: np.ndarray) -> None:
    if "vertices" in item:
        item["vertices"] = [[_r(v + d) for v, d in zip(p, delta, strict=False)]
                            for p in item["vertices"]]  # fmt: skip
    else:
        item["center"] = [_r(v + d) for v, d in zip(item["center"], delta, strict=False)]


def move_obstacle_to(
    doc: Mapping[str, Any], scenario: Scenario, index: int, at: Sequence[float]
) -> Doc:
    """Obstacle ``index`` translated so that its reference point (centre, or a polygon's
    area centroid) is at ``at``."""
    new = copy.deepcopy(items(doc, "obstacles"))
    ref = np.asarray(build_shape(scenario.obstacles[index]).reference, dtype=float)
    _translate(new[index], np.asarray(at, dtype=float)[: ref.shape[0]] - ref)
    return _with(doc, "obstacles", new)


def translate_obstacle(doc: Mapping[str, Any], index: int, delta: Point) -> Doc:
    """Obstacle ``index`` translated by ``delta`` (its centre or vertices; a motion's
    waypoints and samples are absolute positions and stay)."""
    new = copy.deepcopy(items(doc, "obstacles"))
    if not 0 <= index < len(new):
        raise IndexError(f"no obstacle {index}")
    _translate(new[index], np.asarray(delta, dtype=float))
    return _with(doc, "obstacles", new)


def index_of(doc: Mapping[str, Any], kind: ItemKind, item_id: str) -> int:
    """The index of the item of ``kind`` whose id is ``item_id`` (``KeyError`` if none)."""
    for i, item in enumerate(doc.get(kind, [])):
        if str(item.get("id")) == item_id:
            return i
    raise KeyError(f"no {kind[:-1]} {item_id!r}")


def move_target(doc: Mapping[str, Any], target_id: str, at: Point) -> Doc:
    """Target ``target_id`` placed at ``at`` (its ``t = 0`` position)."""
    dim = int(doc["dimension"])
    return set_fields(doc, "targets", index_of(doc, "targets", target_id),
                      {"position": _point(at, dim)})  # fmt: skip


def move_robot_start(doc: Mapping[str, Any], index: int, at: Point) -> Doc:
    """Robot ``index`` starting at ``at`` (the rest of its start state kept)."""
    return set_fields(doc, "robots", index, {"start.position": _point(at, int(doc["dimension"]))})


def set_gains(doc: Mapping[str, Any], robots: Sequence[int], gains: Mapping[str, Any]) -> Doc:
    """The controllers of ``robots`` (indices) with ``gains`` (name → value) written.

    Nothing is checked here: a gain the controller does not have, or a value out of
    its range, is the validator's fault to report (``robots[0].controller.k2: …``).
    """
    new = list(items(doc, "robots"))
    for i in robots:
        if not 0 <= i < len(new):
            raise IndexError(f"no robot {i}")
        robot = dict(new[i])
        robot["controller"] = {**robot.get("controller", {}), **copy.deepcopy(dict(gains))}
        new[i] = robot
    return _with(doc, "robots", new)


def set_controllers(
    doc: Mapping[str, Any],
    kind: str,
    original: Mapping[str, Any] | None,
    robots: Sequence[int] | None = None,
) -> Doc:
    """``robots`` (indices; all by default) driven by controller ``kind``.

    A robot gets the controller object it has in ``original`` (the document as loaded
    or last saved; matched by id) when that is of ``kind``, else ``kind``'s defaults.
    ``KeyError`` for an unknown kind.
    """
    if kind not in CONTROLLERS:
        raise KeyError(f"unknown controller {kind!r}")
    written = {str(r.get("id")): r.get("controller") for r in items(original or {}, "robots")}
    new = list(items(doc, "robots"))
    for i in range(len(new)) if robots is None else robots:
        robot = dict(new[i])
        before = written.get(str(robot.get("id")))
        if isinstance(before, Mapping) and before.get("kind") == kind:
            robot["controller"] = copy.deepcopy(dict(before))
        else:
            robot["controller"] = {"kind": kind}
        new[i] = robot
    return _with(doc, "robots", new)
