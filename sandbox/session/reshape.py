"""Resizing and rotating an obstacle by its handles, as pure edits of the document.

The handles of the selected obstacle sit in its local frame, whose origin is its
reference point (a circle's, sphere's, rectangle's or box's centre, a polygon's
area centroid):

- ``radius`` (circle, sphere) on the rim at ``r·(cos −45°, sin −45°)``: the radius
  becomes the handle's distance from the centre;
- ``corner`` (rectangle, box) at the corner ``R(θ)·size/2``: the size becomes twice
  the handle's offset in the shape's own axes (``R(-θ)·p``);
- ``rotate`` (rectangle, polygon) beyond the shape on its +y axis (clear of a new
  path, which leaves along +x): the rectangle's angle becomes the handle's bearing
  from +y, ``atan2(-p_x, p_y)``; a polygon's vertices turn about the centroid by
  that bearing (its handle is drawn at bearing 0).

Like :mod:`sandbox.session.authoring`, nothing here validates: the document does, and a
degenerate result (radius 0) is refused with its JSON path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sandbox.session.authoring import Doc, Point, items, set_fields

__all__ = ["HANDLES", "handle_points", "reshape"]

#: The handles each shape has.
HANDLES: dict[str, tuple[str, ...]] = {
    "circle": ("radius",),
    "sphere": ("radius",),
    "rectangle": ("corner", "rotate"),
    "box": ("corner",),
    "polygon": ("rotate",),
}


def _point(p: np.ndarray, dim: int) -> list[float]:
    return [round(float(v), 4) + 0.0 for v in p[:dim]]


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def handle_points(item: Mapping[str, Any], reference: Point, pad: float) -> dict[str, np.ndarray]:
    """Each handle of obstacle ``item`` in its local frame (``pad``: how far the rotate
    handle stands off the shape)."""
    shape = item.get("shape")
    dim = 3 if shape in ("sphere", "box") else 2
    out: dict[str, np.ndarray] = {}
    if shape in ("circle", "sphere"):  # at -45°: clear of a new path (+x, then +y)
        d = float(item["radius"]) / math.sqrt(2.0)
        out["radius"] = np.array([d, -d] + [0.0] * (dim - 2))
    elif shape == "rectangle":
        half = np.asarray(item["size"], dtype=float) / 2.0
        r = _rot(float(item.get("angle", 0.0)))
        out["corner"] = r @ half
        out["rotate"] = r @ np.array([0.0, half[1] + pad])
    elif shape == "box":
        out["corner"] = np.asarray(item["size"], dtype=float) / 2.0
    elif shape == "polygon":
        v = np.asarray(item["vertices"], dtype=float) - np.asarray(reference, dtype=float)[:2]
        out["rotate"] = np.array([0.0, float(np.max(np.linalg.norm(v, axis=1))) + pad])
    return out


def reshape(
    doc: Mapping[str, Any],
    index: int,
    handle: str,
    at: Sequence[float],
    reference: Point,
) -> Doc:
    """Obstacle ``index`` with handle ``handle`` dragged to ``at`` (local frame; the
    obstacle's reference point ``reference`` is its origin)."""
    item = items(doc, "obstacles")[index]
    shape = str(item.get("shape"))
    if handle not in HANDLES.get(shape, ()):
        raise KeyError(f"a {shape} has no {handle} handle")
    dim = 3 if shape in ("sphere", "box") else 2
    p = np.zeros(dim)
    given = np.asarray(at, dtype=float)[:dim]
    p[: given.shape[0]] = given
    fields: dict[str, Any]
    if handle == "radius":
        fields = {"radius": round(float(np.linalg.norm(p)), 4)}
    elif handle == "corner" and shape == "box":
        fields = {"size": _point(2.0 * np.abs(p), 3)}
    elif handle == "corner":
        local = _rot(-float(item.get("angle", 0.0))) @ p
        fields = {"size": _point(2.0 * np.abs(local), 2)}
    elif shape == "rectangle":
        fields = {"angle": round(math.atan2(-p[0], p[1]), 6)}
    else:
        c = np.asarray(reference, dtype=float)[:2]
        v = np.asarray(item["vertices"], dtype=float) - c
        turned = v @ _rot(math.atan2(-p[0], p[1])).T + c
        fields = {"vertices": [_point(q, 2) for q in turned]}
    return set_fields(doc, "obstacles", index, fields)
