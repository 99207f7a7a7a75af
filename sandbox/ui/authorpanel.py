"""The *Edit* and *Files* folders of the panel, and clicks in the scene.

- *Edit*: Undo / Redo (also Ctrl-Z and Ctrl-Shift-Z, viser command-palette
  hotkeys), *Add* (a shape, a robot or a target) and *Place by clicking* (the next
  click in the scene places it; a polygon takes one click per vertex and *Finish
  polygon*, or a click on its first vertex), *Object* (the item whose exact fields
  are shown below it; a click in the scene on an object selects it too) and
  *Delete*.
- *Files*: *Save as* a name in the work folder, *Download JSON*, *Upload JSON*.

Callbacks only enqueue :mod:`sandbox.session.edit_commands` commands.  :meth:`AuthorPanel.sync`
(session thread) follows :attr:`SessionState.document`: the fields are rebuilt
when the selection changes and otherwise only get the values in force (after a
refusal too), and the polygon being clicked is drawn in the scene.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.robots.models import MODELS
from sandbox.scenario import build_shape
from sandbox.session import authoring as a
from sandbox.session import commands as c
from sandbox.session import edit_commands as e
from sandbox.session import motions as m
from sandbox.session.state import SessionState
from sandbox.ui.edit_fields import DEG, Fields, motion_fields, start_fields
from sandbox.ui.meshes import circle_ring, polyline_segments, region_outline
from sandbox.ui.shapehandles import ShapeHandles
from sandbox.ui.waypoints import WaypointHandles

__all__ = ["AuthorPanel", "add_edit_shortcuts"]

ROOT = "/authoring"
_NONE = "—"
#: The selection outline and the polygon being clicked: a vivid orange.
_EDGE = (255, 110, 0)


def add_edit_shortcuts(gui: viser.GuiApi, enqueue: Callable[[c.Command], None]) -> list[Any]:
    """Ctrl-Z = undo, Ctrl-Shift-Z = redo (Cmd on a Mac): command-palette hotkeys."""
    out = []
    for label, modifier, make in (
        ("Undo", "cmd/ctrl", e.Undo),
        ("Redo", "cmd/ctrl+shift", e.Redo),
    ):
        handle = gui.add_command(label, hotkey="Z", modifier=modifier)  # type: ignore[arg-type]

        def fire(_: Any, make: Callable[[], c.Command] = make) -> None:
            enqueue(make())

        handle.on_trigger(fire)
        out.append(handle)
    return out


class AuthorPanel:
    """The authoring widgets of one tab (built and synced on the session thread)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        scene: viser.SceneApi,
        enqueue: Callable[[c.Command], None],
        *,
        order: float = 3.5,
    ) -> None:
        self.gui, self.scene, self.enqueue = gui, scene, enqueue
        self._rev = -1
        self._scene_rev = -1
        self._layout: object = None
        self._built: Fields | None = None
        #: The selected object's path and waypoint handles.
        self.waypoints = WaypointHandles(scene, enqueue)
        #: The selected obstacle's resize and rotate handles.
        self.shapes = ShapeHandles(scene, enqueue)
        self._fields_folder: viser.GuiFolderHandle | None = None
        self._objects: list[tuple[a.ItemKind, int]] = []
        self._drawn: tuple[object, ...] | None = None
        self._marked: tuple[object, ...] | None = None
        self._marked_name: str | None = None
        put = enqueue
        with gui.add_folder("Edit", order=order) as self.folder:
            self.undo = gui.add_button("Undo", icon=viser.Icon.ARROW_BACK_UP, hint="Ctrl-Z")
            self.redo = gui.add_button(
                "Redo", icon=viser.Icon.ARROW_FORWARD_UP, hint="Ctrl-Shift-Z"
            )
            self.what = gui.add_dropdown(
                "Add", a.placeable(2), hint="What the next click in the scene places."
            )
            self.arm = gui.add_button("Place by clicking", icon=viser.Icon.CLICK)
            self.finish = gui.add_button("Finish polygon", icon=viser.Icon.POLYGON, visible=False)
            self.hint = gui.add_markdown("")
            self.object = gui.add_dropdown(
                "Object", [_NONE], hint="The object whose exact values are shown below."
            )
        with gui.add_folder("Files", order=order + 0.1):
            self.name = gui.add_text("Save as", "my_scenario", hint="A name: letters, digits, - _")
            self.save = gui.add_button("Save", icon=viser.Icon.DEVICE_FLOPPY,
                                       hint="Save in the work folder (serve --workdir).")  # fmt: skip
            self.download = gui.add_button("Download JSON", icon=viser.Icon.DOWNLOAD)
            self.upload = gui.add_upload_button(
                "Upload JSON", icon=viser.Icon.UPLOAD, mime_type="application/json"
            )
        self.undo.on_click(lambda ev: put(e.Undo()) if ev.client else None)
        self.redo.on_click(lambda ev: put(e.Redo()) if ev.client else None)
        self.finish.on_click(lambda ev: put(e.FinishPolygon()) if ev.client else None)
        self.download.on_click(lambda ev: put(e.Download()) if ev.client else None)
        self._armed: str | None = None

        @self.arm.on_click
        def _(ev: Any) -> None:
            if ev.client is None:
                return
            what = self.what.value if self.what.value in self.what.options else None
            put(e.Arm(None if self._armed is not None else what))

        @self.object.on_update
        def _(ev: Any) -> None:
            if ev.client is None or self.object.value not in self.object.options:
                return
            k = list(self.object.options).index(self.object.value)
            kind, index = self._objects[k - 1] if k > 0 else (None, None)
            put(e.Select(kind, index))

        @self.save.on_click
        def _(ev: Any) -> None:
            if ev.client is not None:
                put(e.Save(str(self.name.value)))

        @self.upload.on_upload
        def _(ev: Any) -> None:
            if ev.client is not None:
                f = self.upload.value
                put(e.Upload(str(f.name), bytes(f.content)))

        @scene.on_click()
        def _(ev: viser.SceneClickEvent) -> None:
            o, d = ev.ray_origin, ev.ray_direction
            put(e.SceneClick(tuple(map(float, o)), tuple(map(float, d))))  # type: ignore[arg-type]

        add_edit_shortcuts(gui, enqueue)

    # -- sync (session thread) -----------------------------------------------------

    def sync(self, state: SessionState) -> None:
        self._mark(state)
        self.waypoints.sync(state)
        self.shapes.sync(state)
        doc = state.document
        new_scene = state.scene_rev != self._scene_rev
        if doc.rev == self._rev and not new_scene:
            return
        self._rev = doc.rev
        self._scene_rev = state.scene_rev
        dim = state.dim
        self.folder.visible = True
        options = a.placeable(dim)
        if list(self.what.options) != options:
            self.what.options = options
        h = doc.history
        self.undo.disabled, self.redo.disabled = not h.can_undo, not h.can_redo
        self.undo.hint = f"Undo {h.undo_label()} (Ctrl-Z)" if h.can_undo else "Nothing to undo"
        self.redo.hint = (
            f"Redo {h.redo_label()} (Ctrl-Shift-Z)" if h.can_redo else "Nothing to redo"
        )
        for w in (self.arm, self.what, self.object, self.save, self.download):
            w.disabled = not doc.editable
        self._armed = doc.armed
        self.arm.label = "Cancel placing" if doc.armed else "Place by clicking"
        self.finish.visible = doc.armed == "polygon"
        self.hint.content = _hint(doc.armed, len(doc.vertices), doc.editable)
        self._sync_objects(state)
        self._sync_fields(state)
        self._draw(state)

    def _sync_objects(self, state: SessionState) -> None:
        data = state.document.data or {}
        self._objects, labels = [], [_NONE]
        for kind in ("obstacles", "targets", "robots"):
            for i, item in enumerate(data.get(kind, [])):
                self._objects.append((kind, i))  # type: ignore[arg-type]
                labels.append(a.item_label(kind, item))  # type: ignore[arg-type]
        if list(self.object.options) != labels:
            self.object.options = labels
        sel = state.document.selected
        value = labels[self._objects.index(sel) + 1] if sel in self._objects else _NONE
        if self.object.value != value:
            self.object.value = value  # type: ignore[misc]

    def _sync_fields(self, state: SessionState) -> None:
        doc = state.document
        sel = doc.selected
        item = None
        if sel is not None and doc.data is not None:
            item = doc.data[sel[0]][sel[1]]
        layout = None
        if item is not None:
            model = item.get("model", {}).get("kind") if sel and sel[0] == "robots" else None
            motion = (m.motion_kind(item), len(m.path_points(item)))
            layout = (sel, item.get("shape"), item.get("id"), state.dim, model, motion)
        if layout != self._layout:
            self._layout = layout
            if self._fields_folder is not None:
                self._fields_folder.remove()
                self._fields_folder = None
            self._built = None
            if item is not None and sel is not None:
                with self.folder:
                    self._fields_folder = self.gui.add_folder(a.item_label(sel[0], item))
                    with self._fields_folder:
                        self._built = Fields(self.gui, self.enqueue, state.dim, *sel, item)
                        self._build_fields(state, self._built, item)
        if item is not None and self._built is not None:
            self._built.sync(item)

    @property
    def _fields(self) -> dict[str, Any]:
        """The exact-value widgets shown, by document key."""
        return self._built.handles if self._built is not None else {}

    def _build_fields(self, state: SessionState, f: Fields, item: Any) -> None:
        gui, put, dim = self.gui, self.enqueue, state.dim
        kind, index = f.kind, f.index
        shape = item.get("shape")
        if kind == "obstacles":
            if shape == "polygon":
                assert state.document.scenario is not None
                ref = build_shape(state.document.scenario.obstacles[index]).reference
                centroid = (float(ref[0]), float(ref[1]))
                h = gui.add_vector2("Centroid", centroid, step=0.01,
                                    hint="The area centroid; moving it moves every vertex.")  # fmt: skip

                def moved(ev: Any) -> None:
                    if ev.client is not None:
                        put(e.MoveObstacleTo(index, tuple(float(v) for v in h.value)))

                h.on_update(moved)
                f.number("rf (m)", "rf", "Rounding radius of concave corners (Definition 14).")
                n = len(item.get("vertices", []))
                gui.add_markdown(f"{n} vertices (drag the polygon to move it).")
            else:
                f.vector("Centre (m)", "center", "Centre at t = 0.")
            if shape in ("circle", "sphere"):
                f.number("Radius (m)", "radius", "Radius, > 0.")
            if shape in ("rectangle", "box"):
                f.vector("Size (m)", "size", "Edge lengths before rotation, > 0.")
            if shape == "rectangle":
                f.number("Angle (°)", "angle", "Counter-clockwise about the centre.", DEG)
            motion_fields(f, item)
        elif kind == "targets":
            f.vector("Position (m)", "position", "Position at t = 0.")
            motion_fields(f, item)
        else:
            f.vector("Start (m)", "start.position", "Start position.")
            start_fields(f, item)
            f.number("Radius (m)", "model.radius", "Robot radius R.")
            targets = [str(t.get("id")) for t in (state.document.data or {}).get("targets", [])]
            if targets:
                f.choice("Target", "target", targets,
                         lambda v: e.SetFields(kind, index, (("target", v),)))  # fmt: skip
            models = [k for k, spec in MODELS.items() if dim in spec.dims]
            f.choice("Model", "model.kind", models, lambda v: e.SetRobotModel(index, v))
            f.choice("Controller", "controller.kind", list(CONTROLLERS),
                     lambda v: e.SetRobotController(index, v))  # fmt: skip
        delete = gui.add_button("Delete", icon=viser.Icon.TRASH, color="red")
        delete.on_click(lambda ev: put(e.Delete(kind, index)) if ev.client else None)

    def _mark(self, state: SessionState) -> None:
        """Outline the selected object: a child of its scene node, so it moves with it."""
        sel, setup = state.document.selected, state.setup
        key = (sel, state.scene_rev, state.world_rev)
        if key == self._marked:
            return
        self._marked = key
        if self._marked_name is not None:
            self.scene.remove_by_name(self._marked_name)
            self._marked_name = None
        if sel is None or setup is None:
            return
        kind, i = sel
        world = setup.world
        lo, hi = (np.asarray(b, dtype=float) for b in world.bounds)
        pad = 0.012 * float(np.max(hi - lo))
        if kind == "obstacles" and i < len(world.obstacles):
            name = f"/sandbox/obstacles/{i}/selected"  # the node's local frame
            segs = region_outline(world.obstacles[i].shape, pad, 0.0, pad / 20.0)
        elif kind == "targets" and i < len(world.targets):
            name = f"/sandbox/targets/{list(world.targets)[i]}/selected"
            segs = circle_ring(4.0 * pad)
        elif kind == "robots" and i < len(setup.robots):
            name = f"/sandbox/starts/{i}/selected"
            segs = circle_ring(setup.robots[i].model_params.radius + pad)
        else:
            return
        self.scene.add_line_segments(name, segs, _EDGE, thickness=4.0, thickness_units="screen")
        self._marked_name = name

    def _draw(self, state: SessionState) -> None:
        """The polygon being clicked, as a polyline with its vertices."""
        doc = state.document
        key = (tuple(doc.vertices), doc.armed == "polygon")
        if key == self._drawn:
            return
        self._drawn = key
        self.scene.remove_by_name(f"{ROOT}/polygon")
        if doc.armed != "polygon" or not doc.vertices:
            return
        pts = np.asarray(doc.vertices, dtype=float)
        z = 0.02
        if len(pts) > 1:
            self.scene.add_line_segments(f"{ROOT}/polygon/edges", polyline_segments(pts, z),
                                         _EDGE, thickness=3.0, thickness_units="screen")  # fmt: skip
        marks = np.concatenate([pts, np.full((len(pts), 1), z)], axis=1)
        lo, hi = state.setup.world.bounds if state.setup is not None else (pts.min(0), pts.max(0))
        size = 0.012 * float(np.max(np.asarray(hi) - np.asarray(lo)))
        self.scene.add_point_cloud(f"{ROOT}/polygon/vertices", marks, colors=_EDGE,
                                   point_size=size, point_shape="circle")  # fmt: skip


def _hint(armed: str | None, vertices: int, editable: bool) -> str:
    if not editable:
        return "_This scenario was built in code: it cannot be edited._"
    if armed == "polygon":
        return (
            f"**Click the polygon's vertices** ({vertices} so far); *Finish polygon* or a "
            "click on the first vertex closes it."
        )
    if armed is not None:
        return f"**Click in the scene** to place a {armed}."
    return (
        "Click an object in the scene to select it; drag it to move it, its dots to "
        "resize or rotate it."
    )
