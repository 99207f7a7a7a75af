"""Motions of obstacles and targets as pure edits of the scenario document.

The scenario format's motion kinds (CONTRACTS.md, :mod:`sandbox.scenario.parts`):
``static`` (the default, written as no ``motion`` key), ``constant_velocity``
``p(t) = p0 + v·t``, ``waypoints`` (constant-speed travel ``p0 → points[0] → …``,
``loop`` closes back to p0), ``sine`` (eq. 5.4.1, ``p0 + s·û + A·sin(κ·s)·n̂``) and
``samples`` (absolute positions at increasing times, linear in between).

Like :mod:`sandbox.session.authoring`, every function takes a document and returns a
new one and none validates: :class:`sandbox.session.document.Document` runs the result
through :func:`~sandbox.scenario.validate_scenario`.  Waypoints and samples are
absolute positions (m); a drag of the object itself translates only ``p0``.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sandbox.session.authoring import Doc, ItemKind, Point, default_size, items, nice, set_fields

__all__ = [
    "MOTION_KINDS",
    "add_waypoint",
    "default_motion",
    "motion_kind",
    "move_waypoint",
    "path_points",
    "remove_waypoint",
    "set_motion",
]

#: The motion kinds the *Motion* dropdown offers, in the format's order.
MOTION_KINDS = ("static", "constant_velocity", "waypoints", "sine", "samples")
#: Seconds between the samples an author adds.
_SAMPLE_GAP = 10.0


def _r(x: float) -> float:
    v = round(float(x), 4)
    return 0.0 if v == 0 else v


def motion_kind(item: Mapping[str, Any]) -> str:
    """The kind of ``item``'s motion (``static`` without one)."""
    motion = item.get("motion")
    return str(motion.get("kind", "static")) if isinstance(motion, Mapping) else "static"


def _inside(doc: Mapping[str, Any], p: np.ndarray) -> list[float]:
    lo = np.asarray(doc["bounds"]["min"], dtype=float)
    hi = np.asarray(doc["bounds"]["max"], dtype=float)
    return [_r(v) for v in np.clip(p, lo, hi)]


def _step(doc: Mapping[str, Any], dim: int, k: int) -> np.ndarray:
    """The ``k``-th offset of a new waypoint: 3 default sizes along x, then y, -x, -y."""
    d = 3.0 * default_size(doc)
    out = np.zeros(dim)
    out[k % 2] = d if k % 4 < 2 else -d
    return out


def default_motion(doc: Mapping[str, Any], p0: Point, kind: str) -> dict[str, Any] | None:
    """A motion of ``kind`` for an object at ``p0`` (``None`` for ``static``).

    Speeds are a 200th of the scene per second (1, 2 or 5 × a power of ten); a new
    path is two waypoints (or samples) three default sizes apart, inside the bounds.
    """
    dim = int(doc["dimension"])
    p = np.asarray(p0, dtype=float)[:dim]
    span = float(max(h - lo for lo, h in zip(doc["bounds"]["min"], doc["bounds"]["max"],
                                              strict=True)))  # fmt: skip
    speed = nice(span / 200.0)
    first = p + _step(doc, dim, 0)
    second = first + _step(doc, dim, 1)
    if kind == "static":
        return None
    if kind == "constant_velocity":
        return {"kind": kind, "velocity": [speed] + [0.0] * (dim - 1)}
    if kind == "waypoints":
        points = [_inside(doc, first), _inside(doc, second)]
        return {"kind": kind, "points": points, "speed": speed, "loop": True}
    if kind == "sine":
        return {"kind": kind, "direction": [1.0] + [0.0] * (dim - 1), "speed": 0.09,
                "amplitude": 1.0, "wavenumber": 0.15}  # fmt: skip  # eq. 5.4.1's values
    if kind == "samples":
        return {"kind": kind, "times": [0.0, _SAMPLE_GAP, 2 * _SAMPLE_GAP],
                "points": [_inside(doc, p), _inside(doc, first), _inside(doc, second)]}  # fmt: skip
    raise KeyError(f"unknown motion kind {kind!r}")


def set_motion(doc: Mapping[str, Any], kind: ItemKind, index: int, motion: str, p0: Point) -> Doc:
    """Item ``index`` of ``kind`` (an obstacle or target at ``p0``) given a new
    ``motion`` kind with :func:`default_motion`'s values; the same kind keeps its own."""
    item = items(doc, kind)[index]
    if motion_kind(item) == motion:
        return copy.deepcopy(dict(doc))
    return set_fields(doc, kind, index, {"motion": default_motion(doc, p0, motion)})


def path_points(item: Mapping[str, Any]) -> list[list[float]]:
    """The draggable points of ``item``'s motion (waypoints or samples), else ``[]``."""
    motion = item.get("motion")
    if not isinstance(motion, Mapping) or motion.get("kind") not in ("waypoints", "samples"):
        return []
    return [list(map(float, p)) for p in motion.get("points", [])]


def _motion(doc: Mapping[str, Any], kind: ItemKind, index: int) -> dict[str, Any]:
    motion = items(doc, kind)[index].get("motion")
    if not isinstance(motion, Mapping) or motion.get("kind") not in ("waypoints", "samples"):
        raise ValueError(f"{kind[:-1]} {index} has no waypoints")
    return copy.deepcopy(dict(motion))


def move_waypoint(
    doc: Mapping[str, Any], kind: ItemKind, index: int, k: int, at: Sequence[float]
) -> Doc:
    """Waypoint (or sample) ``k`` of item ``index``'s motion at ``at``, kept inside the
    bounds (``IndexError`` when there is no such point)."""
    motion = _motion(doc, kind, index)
    if not 0 <= k < len(motion["points"]):
        raise IndexError(f"no waypoint {k}")
    dim = int(doc["dimension"])
    motion["points"][k] = _inside(doc, np.asarray(at, dtype=float)[:dim])
    return set_fields(doc, kind, index, {"motion": motion})


def add_waypoint(doc: Mapping[str, Any], kind: ItemKind, index: int) -> Doc:
    """One more waypoint (sample, 10 s after the last) past the last one."""
    motion = _motion(doc, kind, index)
    dim = int(doc["dimension"])
    pts = motion["points"]
    last = np.asarray(pts[-1], dtype=float)
    motion["points"] = [*pts, _inside(doc, last + _step(doc, dim, len(pts)))]
    if motion["kind"] == "samples":
        motion["times"] = [*motion["times"], _r(float(motion["times"][-1]) + _SAMPLE_GAP)]
    return set_fields(doc, kind, index, {"motion": motion})


def remove_waypoint(doc: Mapping[str, Any], kind: ItemKind, index: int) -> Doc:
    """The motion without its last waypoint (and sample time); one always stays."""
    motion = _motion(doc, kind, index)
    if len(motion["points"]) <= 1:
        raise ValueError("a path keeps at least one waypoint")
    motion["points"] = motion["points"][:-1]
    if motion["kind"] == "samples":
        motion["times"] = motion["times"][:-1]
    return set_fields(doc, kind, index, {"motion": motion})
