"""The selected object's motion in the scene: its path and one handle per waypoint.

Only for the selected obstacle or target (session thread).  Its path is drawn as
an orange polyline: ``p0 → points[0] → …`` (back to ``p0`` with ``loop``) for
``waypoints``, the samples for ``samples``, and the trajectory over the run's
duration for ``constant_velocity`` and ``sine`` (eq. 5.4.1).  Each waypoint or
sample has a numbered handle (viser transform controls, XY translation in 2-D);
a drag only enqueues :class:`~sandbox.session.edit_commands.MoveWaypoint`: while it lasts the
path is drawn through the handle, and when it ends the document validates it as
every edit (an accepted drag is one undo step; a refused one puts the handle back).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from sandbox.report.style import Scale
from sandbox.session import authoring as a
from sandbox.session import commands as c
from sandbox.session import edit_commands as e
from sandbox.session import motions as m
from sandbox.session.state import SessionState
from sandbox.ui.meshes import polyline_segments, xyz

__all__ = ["ROOT", "WaypointHandles", "dot_drag_command", "waypoint_command"]

ROOT = "/authoring/motion"
#: The path and its handles: the selection's orange.
_EDGE = (255, 110, 0)
#: Points of a drawn constant-velocity or sine trajectory.
_SAMPLES = 240


def waypoint_command(
    event: viser.TransformControlsEvent, kind: a.ItemKind, index: int, k: int
) -> e.MoveWaypoint | None:
    """The command for one phase of a waypoint handle's drag (callback side)."""
    if event.phase == "start":
        return None
    pos = tuple(float(v) for v in event.target.position)
    return e.MoveWaypoint(kind, index, k, pos, final=event.phase == "end")


def dot_drag_command(
    event: viser.SceneNodeDragEvent,  # type: ignore[type-arg]
    at: np.ndarray,
    kind: a.ItemKind,
    index: int,
    k: int,
) -> e.MoveWaypoint | None:
    """The command for one phase of a drag of a handle's dot, which sits at ``at``.

    The dot stays put while it is dragged (a ghost follows the pointer), so the
    grab point is fixed and the pointer's travel from it is the waypoint's.
    """
    if event.phase == "start":
        return None
    travel = np.subtract(event.end_position, event.start_position)
    pos = tuple(float(v) for v in np.asarray(at, dtype=float) + travel)
    return e.MoveWaypoint(kind, index, k, pos, final=event.phase == "end")


class WaypointHandles:
    """The path and waypoint handles of the selected object (session thread only)."""

    def __init__(self, scene: viser.SceneApi, enqueue: Callable[[c.Command], None]) -> None:
        self.scene, self.enqueue = scene, enqueue
        self._handles_key: object = None
        self._path_key: object = None
        self._rev = -1
        self._seen: object = None
        self._ghost_at: np.ndarray | None = None
        #: The handles shown, in waypoint order.
        self.handles: list[viser.TransformControlsHandle] = []
        #: The path drawn, ``(n, 3)`` (empty: none).
        self.path = np.zeros((0, 3))

    def _clear_handles(self) -> None:
        self.scene.remove_by_name(f"{ROOT}/handles")
        self.handles = []

    def sync(self, state: SessionState) -> None:
        """Show the selected object's path and handles (nothing for a static one)."""
        doc, setup = state.document, state.setup
        seen = (doc.selected, doc.rev, state.world_rev, state.scene_rev, id(setup))
        if seen == self._seen:  # every frame: nothing to do unless an edit happened
            return
        self._seen = seen
        sel = doc.selected
        item: dict[str, Any] | None = None
        if sel is not None and sel[0] != "robots" and doc.data is not None and setup is not None:
            found = doc.data.get(sel[0], [])
            item = found[sel[1]] if sel[1] < len(found) else None
        if item is None or sel is None or setup is None or m.motion_kind(item) == "static":
            if self._handles_key is not None or self._path_key is not None:
                self._clear_handles()
                self.scene.remove_by_name(f"{ROOT}/path")
                self.scene.remove_by_name(f"{ROOT}/ghost")
                self.path, self._ghost_at = np.zeros((0, 3)), None
            self._handles_key = self._path_key = None
            return
        dim = setup.world.dim
        lo, hi = (np.asarray(b, dtype=float) for b in setup.world.bounds)
        scale = Scale(float(np.max(hi - lo)))
        z = 2.0 * scale.lift if dim == 2 else 0.0
        points = m.path_points(item)
        if doc.dragged is None:  # an edit (or a refused drag) puts the handles in force
            self._rev = doc.rev
        key = (sel, tuple(map(tuple, points)), self._rev, state.scene_rev)
        if key != self._handles_key:  # not while a handle is dragged: the browser moves it
            self._handles_key = key
            self._clear_handles()
            for k, p in enumerate(points):
                self.handles.append(self._handle(sel, k, xyz(np.asarray(p), z), scale, dim))
        self._ghost(state, sel, scale, z)
        path = self._path(state, sel, item, points)
        path_key = (sel, path.tobytes(), state.scene_rev)
        if path_key != self._path_key:
            self._path_key = path_key
            self.path = path
            segs = polyline_segments(path, z)
            self.scene.add_line_segments(f"{ROOT}/path", segs, _EDGE, thickness=2.5,
                                         thickness_units="screen")  # fmt: skip

    def _ghost(
        self, state: SessionState, sel: tuple[a.ItemKind, int], scale: Scale, z: float
    ) -> None:
        """A marker at the dragged point while a handle's dot is dragged."""
        dragged = state.document.dragged
        at = None if dragged is None or dragged[:2] != sel else xyz(np.asarray(dragged[3]), z)
        same = (at is None) == (self._ghost_at is None) and (
            at is None or np.array_equal(at, self._ghost_at)  # type: ignore[arg-type]
        )
        if not same:
            self.scene.remove_by_name(f"{ROOT}/ghost")
            if at is not None:
                self.scene.add_icosphere(f"{ROOT}/ghost", radius=0.7 * scale.marker,
                                         color=_EDGE, opacity=0.6, position=at,
                                         cast_shadow=False)  # fmt: skip
        self._ghost_at = at

    def _path(
        self, state: SessionState, sel: tuple[a.ItemKind, int], item: Any, points: list[Any]
    ) -> np.ndarray:
        """The drawn path: through the dragged handle while a drag lasts."""
        assert state.setup is not None
        world = state.setup.world
        kind, index = sel
        pts = [np.asarray(p, dtype=float) for p in points]
        dragged = state.document.dragged
        k = dragged[2] if dragged is not None and dragged[:2] == sel else None
        if isinstance(k, int) and 0 <= k < len(pts):
            assert dragged is not None
            pts[k] = np.asarray(dragged[3], dtype=float)[: world.dim]
        motion = m.motion_kind(item)
        if kind == "obstacles":
            if index >= len(world.obstacles):
                return np.zeros((0, world.dim))
            obstacle = world.obstacles[index]
            p0 = np.asarray(obstacle.shape.reference, dtype=float)
            at = obstacle.motion.at
        else:
            target = list(world.targets.values())[index]
            p0 = np.asarray(target.position, dtype=float)
            at = target.motion.at
        if motion == "waypoints":
            loop = bool(item["motion"].get("loop", False))
            return np.asarray([p0, *pts, *([p0] if loop else [])], dtype=float)
        if motion == "samples":
            return np.asarray(pts, dtype=float)
        ts = np.linspace(0.0, state.setup.config.duration, _SAMPLES)
        return np.asarray([at(float(t), p0).position for t in ts], dtype=float)

    def _handle(
        self, sel: tuple[a.ItemKind, int], k: int, at: np.ndarray, scale: Scale, dim: int
    ) -> viser.TransformControlsHandle:
        kind, index = sel
        name = f"{ROOT}/handles/{k}"
        ctrl = self.scene.add_transform_controls(
            name,
            scale=0.6 * scale.gizmo,
            active_axes=(True, True, dim == 3),
            disable_rotations=True,
            depth_test=False,
            position=at,
        )
        dot = self.scene.add_icosphere(f"{name}/dot", radius=scale.marker, color=_EDGE,
                                       cast_shadow=False)  # fmt: skip
        self.scene.add_label(f"{name}/label", str(k + 1), position=(scale.marker, scale.marker,
                             0.0), font_screen_scale=0.9)  # fmt: skip

        @ctrl.on_update
        async def _(event: viser.TransformControlsEvent) -> None:
            cmd = waypoint_command(event, kind, index, k)
            if cmd is not None:
                self.enqueue(cmd)

        @dot.on_drag
        async def _(event: viser.SceneNodeDragEvent) -> None:  # type: ignore[type-arg]
            cmd = dot_drag_command(event, at, kind, index, k)
            if cmd is not None:
                self.enqueue(cmd)

        return ctrl
