"""Resize and rotate handles of the selected obstacle (session thread).

One dot per handle of :data:`sandbox.session.reshape.HANDLES`, a child of the
obstacle's scene node (its local frame, so the dots move with it): a circle's or
sphere's radius on its rim, a rectangle's or box's corner (size), a rectangle's or
polygon's rotate handle off its +y side.  A dot stays put while it is dragged (a
ghost follows the pointer); the drag only enqueues
:class:`~sandbox.session.edit_commands.Reshape`, and its end is validated by the document as
every edit (an accepted one is one undo step; a refused one leaves the shape).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from sandbox.report.style import Scale
from sandbox.scenario import build_shape
from sandbox.session import commands as c
from sandbox.session import edit_commands as e
from sandbox.session.reshape import handle_points
from sandbox.session.state import SessionState

__all__ = ["ShapeHandles", "shape_drag_command"]

GHOST = "/authoring/reshape_ghost"
#: Handle colours (waypoints are orange): size handles teal, rotate handles violet.
_COLORS = {"radius": (0, 150, 170), "corner": (0, 150, 170), "rotate": (150, 60, 220)}
_LABELS = {"radius": "radius", "corner": "size", "rotate": "rotate"}


def shape_drag_command(
    event: viser.SceneNodeDragEvent,  # type: ignore[type-arg]
    at: np.ndarray,
    index: int,
    handle: str,
) -> e.Reshape | None:
    """The command for one phase of a drag of a handle's dot, at ``at`` (local frame).

    The dot stays put while dragged, so the pointer's travel from the grab point is
    the handle's.
    """
    if event.phase == "start":
        return None
    travel = np.subtract(event.end_position, event.start_position)
    local = np.asarray(at, dtype=float)
    moved = local + travel[: local.shape[0]]
    pointer = tuple(float(v) for v in event.end_position)
    return e.Reshape(index, handle, tuple(float(v) for v in moved), pointer,
                     final=event.phase == "end")  # fmt: skip


class ShapeHandles:
    """The resize/rotate dots of the selected obstacle (session thread only)."""

    def __init__(self, scene: viser.SceneApi, enqueue: Callable[[c.Command], None]) -> None:
        self.scene, self.enqueue = scene, enqueue
        self._seen: object = None
        self._key: object = None
        self._rev = -1
        self._names: list[str] = []
        self._ghost: tuple[float, ...] | None = None
        #: The handles shown: name → local position (tests read it).
        self.points: dict[str, np.ndarray] = {}

    def _clear(self) -> None:
        for name in self._names:
            self.scene.remove_by_name(name)
        self._names, self.points = [], {}

    def sync(self, state: SessionState) -> None:
        doc, setup = state.document, state.setup
        seen = (doc.selected, doc.rev, state.scene_rev, id(setup))
        if seen == self._seen:
            return
        self._seen = seen
        self._sync_ghost(state)
        sel = doc.selected
        item: dict[str, Any] | None = None
        if sel is not None and sel[0] == "obstacles" and doc.data and doc.scenario and setup:
            found = doc.data.get("obstacles", [])
            item = found[sel[1]] if sel[1] < len(found) else None
        if doc.dragged is None:  # not while dragging: the grab point must stay put
            self._rev = doc.rev
        key = None if item is None or sel is None else (sel, self._rev, state.scene_rev)
        if key == self._key:
            return
        self._key = key
        self._clear()
        if item is None or sel is None or setup is None or doc.scenario is None:
            return
        index = sel[1]
        lo, hi = (np.asarray(b, dtype=float) for b in setup.world.bounds)
        scale = Scale(float(np.max(hi - lo)))
        ref = build_shape(doc.scenario.obstacles[index]).reference
        for name, p in handle_points(item, ref, 2.5 * scale.marker).items():
            self._dot(index, name, p, scale, setup.world.dim)

    def _dot(self, index: int, handle: str, p: np.ndarray, scale: Scale, dim: int) -> None:
        node = f"/sandbox/obstacles/{index}/handles/{handle}"
        at = np.array([p[0], p[1], 1.3 * scale.height]) if dim == 2 else np.asarray(p, float)
        dot = self.scene.add_icosphere(f"{node}/dot", radius=scale.marker, color=_COLORS[handle],
                                       position=at, cast_shadow=False)  # fmt: skip
        self.scene.add_label(f"{node}/label", _LABELS[handle], font_screen_scale=0.8,
                             position=at + np.array([scale.marker, scale.marker, 0.0]))  # fmt: skip
        self._names.append(node)
        self.points[handle] = np.asarray(p, dtype=float)

        @dot.on_drag
        async def _(event: viser.SceneNodeDragEvent) -> None:  # type: ignore[type-arg]
            cmd = shape_drag_command(event, p, index, handle)
            if cmd is not None:
                self.enqueue(cmd)

    def _sync_ghost(self, state: SessionState) -> None:
        """A marker at the pointer while a shape handle is dragged."""
        dragged = state.document.dragged
        at = None
        if dragged is not None and isinstance(dragged[2], str):
            at = tuple(float(v) for v in dragged[3])
        if at == self._ghost:
            return
        self._ghost = at
        self.scene.remove_by_name(GHOST)
        if at is not None and state.setup is not None:
            lo, hi = (np.asarray(b, dtype=float) for b in state.setup.world.bounds)
            r = 0.8 * Scale(float(np.max(hi - lo))).marker
            self.scene.add_icosphere(GHOST, radius=r, color=_COLORS[str(dragged[2])],  # type: ignore[index]
                                     opacity=0.6, position=np.asarray(at[:3]),
                                     cast_shadow=False)  # fmt: skip
