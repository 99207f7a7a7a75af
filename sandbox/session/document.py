"""The scenario document a tab edits: the single source of truth of its scene.

:class:`Document` belongs to a :class:`~sandbox.session.state.SessionState` and runs on
its session thread.  It holds the JSON data of the scenario shown (what
:mod:`sandbox.session.authoring` edits), the :class:`~sandbox.scenario.Scenario` it
validated to, the :class:`~sandbox.sim.engine.Setup` derived from that, the undo
history, the selection and what a click in the scene places.

Edits flow one way: a change made in the browser becomes an edit of the document;
:meth:`Document.commit` validates the new document once, with
:func:`~sandbox.scenario.validate_scenario` as ``reactive-sandbox validate`` validates a
file; an accepted one is derived into a new setup
(:func:`~sandbox.sim.setup.setup_from_scenario`) that the run continues in
(:meth:`~sandbox.session.host.Host.adopt`); an invalid one is refused with the
faults' JSON paths (``robots[0].start.position: robot r1 starts inside or touching
obstacle circle1 …``) in a notification, the scene left as it was.  Nothing is ever
copied back from the running setup into the document: a drag only previews its
object in the running world until it ends, and its end is the edit
(:mod:`sandbox.session.direct`).  Commands reach their handlers through a table by
type (:data:`_HANDLERS`).

The document knows its session only as a :class:`~sandbox.session.host.Host` (what it
reads of it and the two calls it makes), so it imports nothing of the session state.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from sandbox.scenario import Scenario, ScenarioError, build_shape, validate_scenario
from sandbox.session import authoring as a
from sandbox.session import edit_commands as e
from sandbox.session import motions as m
from sandbox.session import picking
from sandbox.session.host import EDIT, MOVE, Change, Host
from sandbox.session.notices import Notice
from sandbox.session.reshape import reshape
from sandbox.session.savefiles import document_bytes
from sandbox.session.undo import History
from sandbox.sim.setup import setup_from_scenario

if TYPE_CHECKING:
    from sandbox.session.loader import Loaded
    from sandbox.sim.engine import Setup

__all__ = ["SHOWN", "Document"]

#: At most this many faults are listed in one notification (all are in the panel).
SHOWN = 6
#: Fields whose change only moves an object (its scene node is kept).
_MOVES = frozenset({"center", "position", "start.position"})


class Document:
    """The edited scenario of one tab (session thread only); see the module docstring."""

    def __init__(self, workdir: Path | None = None) -> None:
        self.workdir = workdir
        self.data: a.Doc | None = None
        self.scenario: Scenario | None = None
        #: The setup derived from :attr:`scenario` (what the run is in, but for a
        #: drag's preview); ``None`` when the scenario was not loaded from a file.
        self.setup: Setup | None = None
        self.history = History()
        #: Bumped on every change of :attr:`data` (the panel's fields follow it).
        self.rev = 0
        self.selected: tuple[a.ItemKind, int] | None = None
        #: What the next click in the scene places (``None``: clicks select).
        self.armed: str | None = None
        #: Polygon vertices clicked so far.
        self.vertices: list[tuple[float, float]] = []
        #: Files to send to the browser: ``(name, content)``; the session sends them.
        self.downloads: list[tuple[str, bytes]] = []
        #: The faults of the last refused edit or upload (the panel lists them).
        self.faults: list[str] = []
        #: The waypoint (``k``) or shape handle (its name) being dragged, ``(kind, index,
        #: k, position)``: a ghost follows it until the drag ends (an edit, or refused).
        self.dragged: tuple[a.ItemKind, int, int | str, tuple[float, ...]] | None = None

    @property
    def editable(self) -> bool:
        return self.data is not None and self.scenario is not None

    # -- loading ---------------------------------------------------------------

    def reset(self, loaded: Loaded) -> None:
        """A new scenario is shown: its document, no history, nothing selected."""
        self.data, self.scenario, self.setup = None, None, None
        if loaded.data is not None:
            try:
                self.scenario = validate_scenario(loaded.data, loaded.name)
                self.data, self.setup = loaded.data, loaded.setup
            except ScenarioError:
                self.scenario = None
        self.history.clear()
        self.selected, self.armed, self.vertices = None, None, []
        self.faults, self.dragged = [], None
        self.rev += 1

    # -- commands --------------------------------------------------------------

    def apply(self, host: Host, cmd: e.EditCommand) -> None:
        """Apply one authoring command (refusals become notices)."""
        if not self.editable:
            host.notify(Notice("Cannot edit", "this scenario was not loaded from a file", "yellow"))
            return
        handler = _HANDLERS.get(type(cmd))
        if handler is None:
            raise ValueError(f"unknown edit {cmd!r}")
        handler(self, host, cmd)

    def _arm(self, host: Host, cmd: e.Arm) -> None:
        self.armed = cmd.what
        self.vertices = []
        self.rev += 1

    def _select(self, host: Host, cmd: e.Select) -> None:
        assert self.data is not None
        found = self.data.get(cmd.kind, []) if cmd.kind is not None else []
        ok = cmd.kind is not None and cmd.index is not None and 0 <= cmd.index < len(found)
        self.selected = (cmd.kind, cmd.index) if ok else None  # type: ignore[assignment]
        self.rev += 1

    def _set_fields(self, host: Host, cmd: e.SetFields) -> None:
        assert self.data is not None
        new = a.set_fields(self.data, cmd.kind, cmd.index, dict(cmd.fields))
        keys = ", ".join(k for k, _ in cmd.fields)
        moved = {k for k, _ in cmd.fields} <= _MOVES
        change = Change(structural=not moved)
        label = f"set {keys} of {self.name(cmd.kind, cmd.index)}"
        self.commit(host, new, label, key=cmd.coalesce_key(), change=change)

    def _move_to(self, host: Host, cmd: e.MoveObstacleTo) -> None:
        assert self.data is not None and self.scenario is not None
        new = a.move_obstacle_to(self.data, self.scenario, cmd.index, cmd.position)
        label = f"move {self.name('obstacles', cmd.index)}"
        self.commit(host, new, label, key=cmd.coalesce_key(), change=Change(structural=False))

    def _delete(self, host: Host, cmd: e.Delete) -> None:
        assert self.data is not None
        name = self.name(cmd.kind, cmd.index)
        if self.commit(host, a.delete(self.data, cmd.kind, cmd.index), f"delete {name}"):
            self.selected = None

    def _model(self, host: Host, cmd: e.SetRobotModel) -> None:
        assert self.data is not None
        new = a.set_robot_model(self.data, cmd.index, cmd.kind)
        self.commit(host, new, f"model {cmd.kind} for {self.name('robots', cmd.index)}")

    def _controller(self, host: Host, cmd: e.SetRobotController) -> None:
        assert self.data is not None
        new = a.set_robot_controller(self.data, cmd.index, cmd.kind)
        self.commit(host, new, f"controller {cmd.kind} for {self.name('robots', cmd.index)}")

    def _motion(self, host: Host, cmd: e.SetMotion) -> None:
        """A new motion kind for an obstacle or a target (:mod:`sandbox.session.motions`)."""
        assert self.data is not None and self.scenario is not None
        self._has_motion(cmd.kind, cmd.index)
        p0 = (
            build_shape(self.scenario.obstacles[cmd.index]).reference
            if cmd.kind == "obstacles"
            else np.asarray(self.scenario.targets[cmd.index].position, dtype=float)
        )
        new = m.set_motion(self.data, cmd.kind, cmd.index, cmd.motion, p0)
        label = f"motion {cmd.motion} for {self.name(cmd.kind, cmd.index)}"
        self.commit(host, new, label, change=MOVE)

    def _waypoint(self, host: Host, cmd: e.MoveWaypoint) -> None:
        assert self.data is not None
        self._has_motion(cmd.kind, cmd.index)
        if not cmd.final:  # only the drawn path follows the handle
            self.dragged = (cmd.kind, cmd.index, cmd.k, cmd.position)
            self.rev += 1
            return
        self.dragged = None
        new = m.move_waypoint(self.data, cmd.kind, cmd.index, cmd.k, cmd.position)
        label = f"move waypoint {cmd.k + 1} of {self.name(cmd.kind, cmd.index)}"
        self.commit(host, new, label, change=MOVE)
        self.rev += 1  # the handle goes to the point in force (clamped, or refused)

    def _add_waypoint(self, host: Host, cmd: e.AddWaypoint) -> None:
        assert self.data is not None
        self._has_motion(cmd.kind, cmd.index)
        new = m.add_waypoint(self.data, cmd.kind, cmd.index)
        self.commit(host, new, f"add a waypoint to {self.name(cmd.kind, cmd.index)}", change=MOVE)

    def _remove_waypoint(self, host: Host, cmd: e.RemoveWaypoint) -> None:
        assert self.data is not None
        self._has_motion(cmd.kind, cmd.index)
        new = m.remove_waypoint(self.data, cmd.kind, cmd.index)
        label = f"remove a waypoint of {self.name(cmd.kind, cmd.index)}"
        self.commit(host, new, label, change=MOVE)

    def _has_motion(self, kind: a.ItemKind, index: int) -> None:
        assert self.data is not None
        if kind == "robots" or not 0 <= index < len(self.data.get(kind, [])):
            raise IndexError(f"no {kind[:-1]} {index} with a motion")

    def _reshape(self, host: Host, cmd: e.Reshape) -> None:
        """A resize or rotate handle of an obstacle dragged (:mod:`sandbox.session.reshape`)."""
        assert self.data is not None and self.scenario is not None
        if not cmd.final:
            self.dragged = ("obstacles", cmd.index, cmd.handle, cmd.pointer)
            self.rev += 1
            return
        self.dragged = None
        ref = build_shape(self.scenario.obstacles[cmd.index]).reference
        new = reshape(self.data, cmd.index, cmd.handle, cmd.position, ref)
        self.commit(host, new, f"{cmd.handle} {self.name('obstacles', cmd.index)}")
        self.rev += 1  # the handles go back to the shape in force

    def _download(self, host: Host, cmd: e.Download) -> None:
        assert self.data is not None
        name = str(self.data.get("name") or "scenario")
        self.downloads.append((f"{name}.json", document_bytes(self.data)))

    def name(self, kind: a.ItemKind, index: int) -> str:
        """The label of item ``index`` of ``kind`` (``obstacle c1 (circle)``)."""
        assert self.data is not None
        found = self.data.get(kind, [])
        return a.item_label(kind, found[index]) if 0 <= index < len(found) else f"{kind} {index}"

    # -- validation and history ----------------------------------------------------

    def validate(self, new: a.Doc) -> tuple[Scenario | None, list[str]]:
        """``new`` validated as ``reactive-sandbox validate`` does: the scenario, or faults."""
        try:
            return validate_scenario(new, str(new.get("name", "scenario"))), []
        except ScenarioError as exc:
            return None, list(exc.faults)

    def commit(
        self,
        host: Host,
        new: a.Doc,
        label: str,
        *,
        key: object | None = None,
        change: Change = EDIT,
        title: str | None = None,
    ) -> bool:
        """Make ``new`` the scenario if it is valid (True), else refuse it with its faults
        (under ``title``, by default ``Refused: <label>``)."""
        assert self.data is not None
        if new == self.data:
            return True
        scenario, faults = self.validate(new)
        if scenario is None:
            self.refuse(host, title or f"Refused: {label}", faults)
            return False
        self.accept(host, new, scenario, label, key=key, change=change)
        return True

    def accept(
        self,
        host: Host,
        new: a.Doc,
        scenario: Scenario,
        label: str,
        *,
        key: object | None = None,
        change: Change = EDIT,
    ) -> None:
        """Make ``new`` (validated as ``scenario``) the document, undoably."""
        assert self.data is not None
        before = self.data
        self._become(host, new, scenario, change)
        self.history.push(before, label, key)

    def refuse(self, host: Host, title: str, faults: list[str], body: str | None = None) -> None:
        """Tell why an edit was refused (``body``, by default the first faults)."""
        self.faults = faults
        if body is None:
            more = f"\n… and {len(faults) - SHOWN} more" if len(faults) > SHOWN else ""
            body = "\n".join(faults[:SHOWN]) + more
        host.notify(Notice(title, body, "yellow"))
        self.rev += 1  # the fields show the values in force again

    def restore(self, host: Host, change: Change = MOVE) -> None:
        """The run back in the document's setup (a drag's preview dropped)."""
        if self.setup is not None and host.setup is not self.setup:
            host.adopt(self.setup, change)

    def _become(self, host: Host, new: a.Doc, scenario: Scenario, change: Change) -> None:
        self.data, self.scenario = new, scenario
        self.setup = setup_from_scenario(scenario)
        self.faults = []
        if self.selected is not None:
            kind, index = self.selected
            if index >= len(new.get(kind, [])):
                self.selected = None
        host.adopt(self.setup, change)
        self.rev += 1

    def _undo(self, host: Host, cmd: e.Undo) -> None:
        self._history_step(host, undo=True)

    def _redo(self, host: Host, cmd: e.Redo) -> None:
        self._history_step(host, undo=False)

    def _history_step(self, host: Host, *, undo: bool) -> None:
        assert self.data is not None
        step = self.history.undo(self.data) if undo else self.history.redo(self.data)
        if step is None:
            host.notify(Notice("Nothing to " + ("undo" if undo else "redo"), "", "yellow"))
            return
        scenario, faults = self.validate(step.doc)
        if scenario is None:  # cannot happen: only valid documents are recorded
            self.refuse(host, "Refused: " + ("undo" if undo else "redo"), faults)
            return
        self._become(host, step.doc, scenario, EDIT)

    # -- placing by clicking -----------------------------------------------------------

    def _click(self, host: Host, cmd: e.SceneClick) -> None:
        assert self.data is not None and host.setup is not None
        p = picking.scene_point(host.setup, cmd.origin, cmd.direction)
        if p is None:
            if self.armed is not None:
                host.notify(Notice("Click inside the scene", "the point is outside its bounds",
                                   "yellow"))  # fmt: skip
            return
        if self.armed is None:
            self.selected = picking.pick(host.setup, host.t, p)
            self.rev += 1
        elif self.armed == "polygon":
            self._vertex(host, p, host.setup)
        else:
            new, kind = picking.placed(self.data, self.armed, p, self.selected)
            if self.commit(host, new, f"add {a.item_label(kind, new[kind][-1])}"):
                self.selected = (kind, len(new[kind]) - 1)
                self.armed = None
                self.rev += 1

    def _vertex(self, host: Host, p: np.ndarray, setup: Setup) -> None:
        lo, hi = setup.world.bounds
        near = 0.02 * float(np.max(np.asarray(hi) - np.asarray(lo)))
        if len(self.vertices) >= 3 and np.linalg.norm(p - self.vertices[0]) <= near:
            self._finish_polygon(host)  # a click on the first vertex closes it
            return
        self.vertices.append((float(p[0]), float(p[1])))
        self.rev += 1

    def _finish_polygon(self, host: Host, cmd: e.FinishPolygon | None = None) -> None:
        assert self.data is not None
        if len(self.vertices) < 3:
            host.notify(Notice("Polygon", "click at least 3 vertices first", "yellow"))
            return
        new = a.add_polygon(self.data, self.vertices)
        if self.commit(host, new, f"add {a.item_label('obstacles', new['obstacles'][-1])}"):
            self.selected = ("obstacles", len(new["obstacles"]) - 1)
            self.armed, self.vertices = None, []
            self.rev += 1


E = TypeVar("E", bound=e.EditCommand)
_Handler = Callable[[Document, Host, Any], None]


def _on(kind: type[E], handler: Callable[[Document, Host, E], None]) -> tuple[type[E], _Handler]:
    """A table entry: ``kind``'s handler (statically checked to take a ``kind``)."""
    return kind, handler


#: Each authoring command's handler (Save and Upload: :mod:`sandbox.session.docfiles`).
_HANDLERS: dict[type[e.EditCommand], _Handler] = dict(
    [
        _on(e.Arm, Document._arm),
        _on(e.SceneClick, Document._click),
        _on(e.FinishPolygon, Document._finish_polygon),
        _on(e.Select, Document._select),
        _on(e.SetFields, Document._set_fields),
        _on(e.MoveObstacleTo, Document._move_to),
        _on(e.Delete, Document._delete),
        _on(e.SetRobotModel, Document._model),
        _on(e.SetRobotController, Document._controller),
        _on(e.SetMotion, Document._motion),
        _on(e.MoveWaypoint, Document._waypoint),
        _on(e.AddWaypoint, Document._add_waypoint),
        _on(e.RemoveWaypoint, Document._remove_waypoint),
        _on(e.Reshape, Document._reshape),
        _on(e.Undo, Document._undo),
        _on(e.Redo, Document._redo),
        _on(e.Download, Document._download),
    ]
)
