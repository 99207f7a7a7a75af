"""Commands a browser tab sends to its session, and the queue that carries them.

viser runs GUI and scene callbacks on a thread pool; they only *enqueue* one of
these immutable commands.  The session's loop thread drains the queue between
simulation steps, applies the commands in order (see
:meth:`sandbox.session.state.SessionState.apply`) and then publishes one frame, so the
simulation state has a single owner and needs no locks.
"""

from __future__ import annotations

import queue
import time
from dataclasses import dataclass, field
from typing import Literal

__all__ = [
    "BeginDrag",
    "CameraMoved",
    "Command",
    "CommandQueue",
    "Drag",
    "DragCommand",
    "DragKind",
    "EndDrag",
    "LoadScenario",
    "MoveObstacle",
    "MoveRobotStart",
    "MoveTarget",
    "Pause",
    "Play",
    "Refused",
    "Reset",
    "ResetGains",
    "ResetView",
    "SelectPoint",
    "SelectRobot",
    "SetController",
    "SetGain",
    "SetOverlay",
    "SetSpeed",
    "Step",
    "TheoremGains",
    "TogglePlay",
]


@dataclass(frozen=True, kw_only=True)
class Command:
    """Base of every command; ``issued`` is the ``perf_counter`` time it was made."""

    issued: float = field(default_factory=time.perf_counter, compare=False)

    def coalesce_key(self) -> object | None:
        """Commands with equal non-``None`` keys in a row keep only the last one."""
        return None


@dataclass(frozen=True)
class Play(Command):
    """Run the simulation in real time × the speed multiplier."""


@dataclass(frozen=True)
class CameraMoved(Command):
    """The browser reported its camera (only its own reports, never the server's sets)."""

    position: tuple[float, ...]
    look_at: tuple[float, ...]

    def coalesce_key(self) -> object:
        return "camera"


@dataclass(frozen=True)
class TogglePlay(Command):
    """Play when paused, pause when playing (the Space key)."""


@dataclass(frozen=True)
class Pause(Command):
    """Stop advancing the simulation."""


@dataclass(frozen=True)
class Step(Command):
    """Advance ``count`` steps of ``dt`` (pauses first)."""

    count: int = 1


@dataclass(frozen=True)
class Reset(Command):
    """Back to ``t = 0`` with the current (possibly edited) world, robots and gains."""


@dataclass(frozen=True)
class ResetView(Command):
    """Frame the camera on the scene bounds again."""


@dataclass(frozen=True)
class SetSpeed(Command):
    """Simulated seconds per real second (0.1 to 100)."""

    multiplier: float

    def coalesce_key(self) -> object:
        return "speed"


@dataclass(frozen=True)
class SelectRobot(Command):
    """Which robot the plots, field and gains refer to (index into the setup)."""

    index: int


@dataclass(frozen=True)
class SelectPoint(Command):
    """Select stationary point ``index`` of the analysis (``None``: none)."""

    index: int | None


@dataclass(frozen=True)
class Refused(Command):
    """A value the browser sent was refused (``message`` says why); shown as a notice."""

    message: str


@dataclass(frozen=True)
class LoadScenario(Command):
    """Replace the scenario by the catalog entry labelled ``label``."""

    label: str


@dataclass(frozen=True)
class SetController(Command):
    """Drive every robot with controller ``kind`` (refused with a reason if unfit)."""

    kind: str


@dataclass(frozen=True)
class SetGain(Command):
    """Set gain ``name`` of the selected robot's controller (and its peers')."""

    name: str
    value: object

    def coalesce_key(self) -> object:
        return ("gain", self.name)


@dataclass(frozen=True)
class ResetGains(Command):
    """Restore the current controller's gains to the scenario's values."""


@dataclass(frozen=True)
class TheoremGains(Command):
    """Apply the thesis's gain design of the current controller (``spec.theorem_gains``)."""


@dataclass(frozen=True)
class SetOverlay(Command):
    """Turn overlay ``name`` on or off."""

    name: str
    on: bool


@dataclass(frozen=True)
class MoveObstacle(Command):
    """Draw obstacle ``index`` with its reference point at ``position`` now."""

    index: int
    position: tuple[float, ...]
    #: The move that ends a drag: the edit of the document (:mod:`sandbox.session.direct`).
    final: bool = False

    def coalesce_key(self) -> object:
        return ("obstacle", self.index)


@dataclass(frozen=True)
class MoveTarget(Command):
    """Put target ``target_id`` at ``position`` now."""

    target_id: str
    position: tuple[float, ...]
    #: The move that ends a drag: the edit of the document (:mod:`sandbox.session.direct`).
    final: bool = False

    def coalesce_key(self) -> object:
        return ("target", self.target_id)


@dataclass(frozen=True)
class MoveRobotStart(Command):
    """Start robot ``index`` at ``position`` (only while paused; resets the run)."""

    index: int
    position: tuple[float, ...]
    #: The move that ends a drag: the edit of the document (:mod:`sandbox.session.direct`).
    final: bool = False

    def coalesce_key(self) -> object:
        return ("start", self.index)


#: What a drag grabs: an obstacle, a target's marker, a robot (moves its start), or a
#: target's transform gizmo.
DragKind = Literal["obstacle", "target", "robot", "gizmo"]


@dataclass(frozen=True)
class DragCommand(Command):
    """One phase of a pointer drag of scene object ``kind``/``key`` (an index or target id).

    ``pointer`` is the grab point on the drag plane (world coordinates) or, for a
    ``"gizmo"``, the gizmo's position.  The scene view turns drags into moves on the
    session thread (:meth:`sandbox.ui.scene.SceneView.drag`).
    """

    kind: DragKind
    key: int | str
    pointer: tuple[float, ...]


@dataclass(frozen=True)
class BeginDrag(DragCommand):
    """The user grabbed the object with the pointer at ``pointer``."""


@dataclass(frozen=True)
class Drag(DragCommand):
    """The pointer moved to ``pointer`` while dragging."""

    def coalesce_key(self) -> object:
        return ("drag", self.kind, self.key)


@dataclass(frozen=True)
class EndDrag(DragCommand):
    """The user released the object with the pointer at ``pointer``.

    It coalesces with the drags before it: it makes the same move, and ends the drag.
    """

    def coalesce_key(self) -> object:
        return ("drag", self.kind, self.key)


class CommandQueue:
    """A thread-safe FIFO of commands with coalescing of repeated drags.

    ``put`` may be called from any thread; ``wait`` and ``drain`` only from the
    session loop.
    """

    def __init__(self) -> None:
        self._q: queue.Queue[Command] = queue.Queue()
        self._held: Command | None = None

    def put(self, command: Command) -> None:
        self._q.put(command)

    def wait(self, timeout: float) -> bool:
        """Block up to ``timeout`` s until a command is pending; True if one is."""
        if self._held is not None:
            return True
        try:
            self._held = self._q.get(timeout=max(0.0, timeout))
        except queue.Empty:
            return False
        return True

    def drain(self) -> list[Command]:
        """Every pending command, in order; a run of same-key moves keeps the last."""
        out: list[Command] = []
        while True:
            if self._held is not None:
                command, self._held = self._held, None
            else:
                try:
                    command = self._q.get_nowait()
                except queue.Empty:
                    break
            key = command.coalesce_key()
            if out and key is not None and out[-1].coalesce_key() == key:
                out[-1] = command
            else:
                out.append(command)
        return out

    def __len__(self) -> int:
        return self._q.qsize() + (self._held is not None)
