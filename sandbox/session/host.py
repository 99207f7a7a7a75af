"""What a scenario document needs of the session it belongs to, and how edits go on.

:class:`~sandbox.session.document.Document` sees its session
(:class:`~sandbox.session.state.SessionState`) only as a :class:`Host`: the setup
running now, the simulated time, a notice to show, and the setup to continue in
after an accepted edit.  :class:`Change` tells the host how to continue; whatever it
says, a run restarts at ``t = 0`` after a robot's controller, or a gain its law's memory
holds, changed (:func:`~sandbox.session.live_edits.restart_reason`): only a change the
memory does not see continues from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from sandbox.session.notices import Notice

if TYPE_CHECKING:
    from sandbox.sim.engine import Setup

__all__ = ["CONTROLLER", "EDIT", "GAIN", "GAINS", "MOVE", "Change", "Host"]


@dataclass(frozen=True)
class Change:
    """How the run continues in the setup of an accepted edit (:meth:`Host.adopt`)."""

    #: Objects were added, removed or reshaped: the scene is rebuilt (the camera stays).
    structural: bool = True
    #: The controllers keep their memory (only gains it does not hold changed).
    keep_memory: bool = False
    #: The gain controls are rebuilt (the controller, or several gains, changed).
    controls: bool = True


#: An authoring edit (fields, objects, models, undo).
EDIT = Change()
#: A move: an object's position, nothing rebuilt.
MOVE = Change(structural=False, controls=False)
#: One gain: the run goes on with the controllers' memory (restarts if the memory holds
#: the gain); the boxes keep the typing.
GAIN = Change(structural=False, keep_memory=True, controls=False)
#: Several gains at once (reset, the thesis's design): the gain controls are rebuilt.
GAINS = Change(structural=False, keep_memory=True)
#: Another controller (the run restarts at t = 0).
CONTROLLER = Change(structural=False)


class Host(Protocol):
    """The session a document belongs to, as the document sees it."""

    @property
    def setup(self) -> Setup | None:
        """The setup running now (the document's, or a drag's preview of it)."""

    @property
    def t(self) -> float:
        """The simulated time now."""

    def notify(self, notice: Notice) -> None:
        """Show ``notice``."""

    def adopt(self, setup: Setup, change: Change) -> None:
        """Continue the run in ``setup``, the document's after an edit."""
