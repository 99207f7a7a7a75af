"""Commands of scenario authoring (see :mod:`sandbox.session.document`).

Like every command (:mod:`sandbox.session.commands`) they are immutable and only
enqueued by viser's callbacks; the session loop applies them, through
:meth:`sandbox.session.document.Document.apply` (:class:`Save` and :class:`Upload`:
:mod:`sandbox.session.docfiles`).
"""

from __future__ import annotations

from dataclasses import dataclass

from sandbox.session.authoring import ItemKind
from sandbox.session.commands import Command

__all__ = [
    "AddWaypoint",
    "Arm",
    "Delete",
    "Download",
    "EditCommand",
    "FinishPolygon",
    "MoveObstacleTo",
    "MoveWaypoint",
    "Redo",
    "RemoveWaypoint",
    "Reshape",
    "Save",
    "SceneClick",
    "Select",
    "SetFields",
    "SetMotion",
    "SetRobotController",
    "SetRobotModel",
    "Undo",
    "Upload",
]


@dataclass(frozen=True)
class EditCommand(Command):
    """Base of the authoring commands."""


@dataclass(frozen=True)
class Arm(EditCommand):
    """The next click in the scene places ``what`` (a shape, ``robot`` or ``target``);
    ``None``: clicks select."""

    what: str | None


@dataclass(frozen=True)
class SceneClick(EditCommand):
    """A click in the scene: the pointer's ray in world coordinates."""

    origin: tuple[float, float, float]
    direction: tuple[float, float, float]


@dataclass(frozen=True)
class FinishPolygon(EditCommand):
    """Close the polygon whose vertices were clicked and add it."""


@dataclass(frozen=True)
class Select(EditCommand):
    """Select item ``index`` of ``kind`` for exact editing (``None``: nothing)."""

    kind: ItemKind | None
    index: int | None


@dataclass(frozen=True)
class SetFields(EditCommand):
    """Set ``fields`` (``(dotted key, value)`` pairs) of item ``index`` of ``kind``."""

    kind: ItemKind
    index: int
    fields: tuple[tuple[str, object], ...]

    def coalesce_key(self) -> object:
        return ("fields", self.kind, self.index, tuple(k for k, _ in self.fields))


@dataclass(frozen=True)
class MoveObstacleTo(EditCommand):
    """Put obstacle ``index``'s reference point (a polygon's centroid) at ``position``."""

    index: int
    position: tuple[float, ...]

    def coalesce_key(self) -> object:
        return ("move to", self.index)


@dataclass(frozen=True)
class Delete(EditCommand):
    """Delete item ``index`` of ``kind``."""

    kind: ItemKind
    index: int


@dataclass(frozen=True)
class SetRobotModel(EditCommand):
    """Give robot ``index`` the model ``kind``."""

    index: int
    kind: str


@dataclass(frozen=True)
class SetRobotController(EditCommand):
    """Drive robot ``index`` (only it) with controller ``kind``."""

    index: int
    kind: str


@dataclass(frozen=True)
class SetMotion(EditCommand):
    """Give obstacle or target ``index`` a motion of ``motion`` kind (default values)."""

    kind: ItemKind
    index: int
    motion: str


@dataclass(frozen=True)
class MoveWaypoint(EditCommand):
    """Waypoint (or sample) ``k`` of item ``index``'s motion dragged to ``position``.

    Only the ``final`` one (the drag ended) is an edit; the others move the drawn
    path while the handle is dragged.
    """

    kind: ItemKind
    index: int
    k: int
    position: tuple[float, ...]
    final: bool = False

    def coalesce_key(self) -> object:
        return ("waypoint", self.kind, self.index, self.k)


@dataclass(frozen=True)
class AddWaypoint(EditCommand):
    """One more waypoint at the end of item ``index``'s path."""

    kind: ItemKind
    index: int


@dataclass(frozen=True)
class RemoveWaypoint(EditCommand):
    """Item ``index``'s path without its last waypoint."""

    kind: ItemKind
    index: int


@dataclass(frozen=True)
class Reshape(EditCommand):
    """Obstacle ``index``'s ``handle`` (:data:`sandbox.session.reshape.HANDLES`) dragged to
    ``position`` in the obstacle's local frame; ``pointer``: where that is in the scene.

    Only the ``final`` one (the drag ended) is an edit.
    """

    index: int
    handle: str
    position: tuple[float, ...]
    pointer: tuple[float, ...]
    final: bool = False

    def coalesce_key(self) -> object:
        return ("reshape", self.index, self.handle)


@dataclass(frozen=True)
class Undo(EditCommand):
    """Go back one edit."""


@dataclass(frozen=True)
class Redo(EditCommand):
    """Go forward one undone edit."""


@dataclass(frozen=True)
class Save(EditCommand):
    """Save the scene as ``name``.json in the work folder."""

    name: str


@dataclass(frozen=True)
class Download(EditCommand):
    """Send the scene's scenario JSON to the browser."""


@dataclass(frozen=True)
class Upload(EditCommand):
    """Load the scenario file ``name`` the user uploaded."""

    name: str
    content: bytes
