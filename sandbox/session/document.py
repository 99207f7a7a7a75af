"""The scenario document a tab edits: validation, undo/redo, save, download, upload.

:class:`Document` belongs to a :class:`~sandbox.session.state.SessionState` and runs on
its session thread.  It holds the JSON data of the scenario shown (what
:mod:`sandbox.session.authoring` edits), the :class:`~sandbox.scenario.Scenario` it
validated to, the undo history, the selection and what a click in the scene
places.

Every edit goes through :meth:`Document.commit`: the new document is validated
by :func:`~sandbox.scenario.validate_scenario`, as ``reactive-sandbox validate``
validates a file, and an invalid one is refused with the faults' JSON paths
(``robots[0].start.position: robot r1 starts inside or touching obstacle
circle1 …``) in a notification, the scene left as it was.  An accepted one
becomes the setup the run continues in (:meth:`SessionState.adopt`).  The
direct manipulations that edit the setup (drags, gains, controller) are brought
into the document when they end (:meth:`Document.after_direct`), validated the
same way: a drag that ends with a robot's start inside an obstacle snaps back.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from sandbox.scenario import Scenario, ScenarioError, build_shape, validate_scenario
from sandbox.session import authoring as a
from sandbox.session import commands as c
from sandbox.session import edit_commands as e
from sandbox.session import motions as m
from sandbox.session.docfiles import SHOWN as _SHOWN
from sandbox.session.docfiles import save_document, upload
from sandbox.session.picking import click_point, pick
from sandbox.session.reshape import reshape
from sandbox.session.savefiles import document_bytes
from sandbox.session.undo import History
from sandbox.sim.setup import setup_from_scenario

if TYPE_CHECKING:
    from sandbox.session.loader import Loaded
    from sandbox.session.state import SessionState

__all__ = ["DIRECT", "Document", "click_point"]

#: Direct edits of the setup that the document follows (moves only when they end).
DIRECT = (
    c.MoveObstacle,
    c.MoveTarget,
    c.MoveRobotStart,
    c.SetGain,
    c.ResetGains,
    c.TheoremGains,
    c.SetController,
)
#: Fields whose change only moves an object (its scene node is kept).
_MOVES = frozenset({"center", "position", "start.position"})


class Document:
    """The edited scenario of one tab (session thread only); see the module docstring."""

    def __init__(self, workdir: Path | None = None) -> None:
        self.workdir = workdir
        self.data: a.Doc | None = None
        self.scenario: Scenario | None = None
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
        self.data, self.scenario = None, None
        if loaded.data is not None:
            try:
                self.scenario = validate_scenario(loaded.data, loaded.name)
                self.data = loaded.data
            except ScenarioError:
                self.data = None
        self.history.clear()
        self.selected, self.armed, self.vertices = None, None, []
        self.faults, self.dragged = [], None
        self.rev += 1

    # -- commands --------------------------------------------------------------

    def apply(self, state: SessionState, cmd: e.EditCommand) -> None:
        """Apply one authoring command (refusals become notices)."""
        if isinstance(cmd, e.Upload):
            upload(self, state, cmd)
            return
        if not self.editable:
            state.notify_refusal("Cannot edit", "this scenario was not loaded from a file")
            return
        assert self.data is not None
        doc = self.data
        if isinstance(cmd, e.Arm):
            self.armed = cmd.what
            self.vertices = []
            self.rev += 1
        elif isinstance(cmd, e.SceneClick):
            self._click(state, cmd)
        elif isinstance(cmd, e.FinishPolygon):
            self._finish_polygon(state)
        elif isinstance(cmd, e.Select):
            if (
                cmd.kind is not None
                and cmd.index is not None
                and (0 <= cmd.index < len(doc.get(cmd.kind, [])))
            ):
                self.selected = (cmd.kind, cmd.index)
            else:
                self.selected = None
            self.rev += 1
        elif isinstance(cmd, e.SetFields):
            new = a.set_fields(doc, cmd.kind, cmd.index, dict(cmd.fields))
            keys = ", ".join(k for k, _ in cmd.fields)
            label = f"set {keys} of {self._name(cmd.kind, cmd.index)}"
            moved = {k for k, _ in cmd.fields} <= _MOVES
            self.commit(state, new, label, key=cmd.coalesce_key(), structural=not moved)
        elif isinstance(cmd, e.MoveObstacleTo):
            assert self.scenario is not None
            new = a.move_obstacle_to(doc, self.scenario, cmd.index, cmd.position)
            label = f"move {self._name('obstacles', cmd.index)}"
            self.commit(state, new, label, key=cmd.coalesce_key(), structural=False)
        elif isinstance(cmd, e.Delete):
            name = self._name(cmd.kind, cmd.index)
            if self.commit(state, a.delete(doc, cmd.kind, cmd.index), f"delete {name}"):
                self.selected = None
        elif isinstance(cmd, e.SetRobotModel):
            new = a.set_robot_model(doc, cmd.index, cmd.kind)
            self.commit(state, new, f"model {cmd.kind} for {self._name('robots', cmd.index)}")
        elif isinstance(cmd, e.SetRobotController):
            new = a.set_robot_controller(doc, cmd.index, cmd.kind)
            label = f"controller {cmd.kind} for {self._name('robots', cmd.index)}"
            self.commit(state, new, label)
        elif isinstance(cmd, e.SetMotion | e.MoveWaypoint | e.AddWaypoint | e.RemoveWaypoint):
            self._motion(state, cmd)
        elif isinstance(cmd, e.Reshape):
            self._reshape(state, cmd)
        elif isinstance(cmd, e.Undo | e.Redo):
            self._undo_redo(state, isinstance(cmd, e.Undo))
        elif isinstance(cmd, e.Save):
            save_document(self, state, cmd.name)
        elif isinstance(cmd, e.Download):
            name = str(doc.get("name") or "scenario")
            self.downloads.append((f"{name}.json", document_bytes(doc)))
        else:
            raise ValueError(f"unknown edit {cmd!r}")

    def _motion(
        self,
        state: SessionState,
        cmd: e.SetMotion | e.MoveWaypoint | e.AddWaypoint | e.RemoveWaypoint,
    ) -> None:
        """A motion edit of an obstacle or a target (:mod:`sandbox.session.motions`)."""
        assert self.data is not None and self.scenario is not None
        if cmd.kind == "robots" or not 0 <= cmd.index < len(self.data.get(cmd.kind, [])):
            raise IndexError(f"no {cmd.kind[:-1]} {cmd.index} with a motion")
        name = self._name(cmd.kind, cmd.index)
        if isinstance(cmd, e.MoveWaypoint):
            if not cmd.final:
                self.dragged = (cmd.kind, cmd.index, cmd.k, cmd.position)
                self.rev += 1
                return
            self.dragged = None
            new = m.move_waypoint(self.data, cmd.kind, cmd.index, cmd.k, cmd.position)
            self.commit(state, new, f"move waypoint {cmd.k + 1} of {name}", structural=False)
            self.rev += 1  # the handle goes to the point in force (clamped, or refused)
        elif isinstance(cmd, e.SetMotion):
            p0 = (
                build_shape(self.scenario.obstacles[cmd.index]).reference
                if cmd.kind == "obstacles"
                else np.asarray(self.scenario.targets[cmd.index].position, dtype=float)
            )
            new = m.set_motion(self.data, cmd.kind, cmd.index, cmd.motion, p0)
            self.commit(state, new, f"motion {cmd.motion} for {name}", structural=False)
        elif isinstance(cmd, e.AddWaypoint):
            new = m.add_waypoint(self.data, cmd.kind, cmd.index)
            self.commit(state, new, f"add a waypoint to {name}", structural=False)
        else:
            new = m.remove_waypoint(self.data, cmd.kind, cmd.index)
            self.commit(state, new, f"remove a waypoint of {name}", structural=False)

    def _reshape(self, state: SessionState, cmd: e.Reshape) -> None:
        """A resize or rotate handle of an obstacle dragged (:mod:`sandbox.session.reshape`)."""
        assert self.data is not None and self.scenario is not None
        if not cmd.final:
            self.dragged = ("obstacles", cmd.index, cmd.handle, cmd.pointer)
            self.rev += 1
            return
        self.dragged = None
        ref = build_shape(self.scenario.obstacles[cmd.index]).reference
        new = reshape(self.data, cmd.index, cmd.handle, cmd.position, ref)
        self.commit(state, new, f"{cmd.handle} {self._name('obstacles', cmd.index)}")
        self.rev += 1  # the handles go back to the shape in force

    def _name(self, kind: a.ItemKind, index: int) -> str:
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
        state: SessionState,
        new: a.Doc,
        label: str,
        *,
        key: object | None = None,
        structural: bool = True,
    ) -> bool:
        """Make ``new`` the scenario if it is valid (True), else refuse it with its faults."""
        assert self.data is not None
        if new == self.data:
            return True
        scenario, faults = self.validate(new)
        if scenario is None:
            self.refuse(state, label, faults)
            return False
        before = self.data
        self._become(state, new, scenario, structural)
        self.history.push(before, label, key)
        return True

    def refuse(self, state: SessionState, label: str, faults: list[str]) -> None:
        self.faults = faults
        shown = "\n".join(faults[:_SHOWN])
        more = f"\n… and {len(faults) - _SHOWN} more" if len(faults) > _SHOWN else ""
        state.notify_refusal(f"Refused: {label}", shown + more)
        self.rev += 1  # the fields show the values in force again

    def _become(
        self, state: SessionState, new: a.Doc, scenario: Scenario, structural: bool = True
    ) -> None:
        self.data, self.scenario = new, scenario
        self.faults = []
        if self.selected is not None:
            kind, index = self.selected
            if index >= len(new.get(kind, [])):
                self.selected = None
        state.adopt(setup_from_scenario(scenario), structural=structural)
        self.rev += 1

    def _undo_redo(self, state: SessionState, undo: bool) -> None:
        assert self.data is not None
        step = self.history.undo(self.data) if undo else self.history.redo(self.data)
        if step is None:
            state.notify_refusal("Nothing to " + ("undo" if undo else "redo"), "")
            return
        scenario, faults = self.validate(step.doc)
        if scenario is None:  # cannot happen: only valid documents are recorded
            self.refuse(state, "undo" if undo else "redo", faults)
            return
        self._become(state, step.doc, scenario)

    def after_direct(self, state: SessionState, cmd: c.Command) -> None:
        """Bring a direct edit of the setup (a drag that ended, a gain) into the document;
        refused (the setup goes back to the document's) when it makes it invalid."""
        if not self.editable or state.setup is None:
            return
        if isinstance(cmd, c.MoveObstacle | c.MoveTarget | c.MoveRobotStart) and not cmd.final:
            return
        assert self.data is not None and self.scenario is not None
        new = a.sync_from_setup(self.data, self.scenario, state.setup)
        if new is self.data:
            return
        label = _direct_label(cmd)
        scenario, faults = self.validate(new)
        if scenario is None:
            self.refuse(state, label, faults)
            state.adopt(setup_from_scenario(self.scenario), structural=False)
            return
        before = self.data
        self.data, self.scenario = new, scenario
        key = ("gain", cmd.name) if isinstance(cmd, c.SetGain) else None
        self.history.push(before, label, key)
        self.rev += 1

    # -- placing by clicking -----------------------------------------------------------

    def _click(self, state: SessionState, cmd: e.SceneClick) -> None:
        assert self.data is not None and state.setup is not None
        world = state.setup.world
        lo, hi = (np.asarray(b, dtype=float) for b in world.bounds)
        z = 0.0 if world.dim == 2 else float(lo[2] + hi[2]) / 2.0
        p = click_point(cmd.origin, cmd.direction, world.dim, z)
        if p is None or np.any(p < lo) or np.any(p > hi):
            if self.armed is not None:
                state.notify_refusal("Click inside the scene", "the point is outside its bounds")
            return
        what = self.armed
        if what is None:
            assert state.sim is not None
            self.selected = pick(state.setup, state.sim.t, p)
            self.rev += 1
            return
        if what == "polygon":
            self._vertex(state, p)
            return
        if what == "robot":
            like = self.selected[1] if self.selected and self.selected[0] == "robots" else None
            new, kind = a.add_robot(self.data, p, like), "robots"
        elif what == "target":
            new, kind = a.add_target(self.data, p), "targets"
        else:
            new, kind = a.add_obstacle(self.data, what, p), "obstacles"
        item = new[kind][-1]
        if self.commit(state, new, f"add {a.item_label(kind, item)}"):  # type: ignore[arg-type]
            self.selected = (kind, len(new[kind]) - 1)  # type: ignore[assignment]
            self.armed = None
            self.rev += 1

    def _vertex(self, state: SessionState, p: np.ndarray) -> None:
        assert state.setup is not None
        lo, hi = state.setup.world.bounds
        near = 0.02 * float(np.max(np.asarray(hi) - np.asarray(lo)))
        if len(self.vertices) >= 3 and np.linalg.norm(p - self.vertices[0]) <= near:
            self._finish_polygon(state)  # a click on the first vertex closes it
            return
        self.vertices.append((float(p[0]), float(p[1])))
        self.rev += 1

    def _finish_polygon(self, state: SessionState) -> None:
        assert self.data is not None
        if len(self.vertices) < 3:
            state.notify_refusal("Polygon", "click at least 3 vertices first")
            return
        new = a.add_polygon(self.data, self.vertices)
        if self.commit(state, new, f"add {a.item_label('obstacles', new['obstacles'][-1])}"):
            self.selected = ("obstacles", len(new["obstacles"]) - 1)
            self.armed, self.vertices = None, []
            self.rev += 1


def _direct_label(cmd: c.Command) -> str:
    if isinstance(cmd, c.MoveObstacle):
        return f"move obstacle {cmd.index}"
    if isinstance(cmd, c.MoveTarget):
        return f"move target {cmd.target_id}"
    if isinstance(cmd, c.MoveRobotStart):
        return f"move the start of robot {cmd.index}"
    if isinstance(cmd, c.SetGain):
        return f"gain {cmd.name}"
    if isinstance(cmd, c.SetController):
        return f"controller {cmd.kind}"
    return type(cmd).__name__
