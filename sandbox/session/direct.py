"""The direct manipulations: gains, controller, drags (the handlers of their commands).

A gain typed or slid in the panel (:class:`~sandbox.session.commands.SetGain`),
*Default gains*, *Theorem gains*, the *Controller* dropdown and the end of a drag in
the scene each become one edit of the scenario document
(:mod:`sandbox.session.authoring`), committed like any other
(:meth:`~sandbox.session.document.Document.commit`): validated once, with the whole
document, then the run continues in the setup derived from it.  The document stays
the single source of truth: nothing is read back from the running setup.

A drag previews its object in the running world while the pointer moves (the setup
is edited, :mod:`sandbox.session.live_edits`; the document is not touched and nothing
is validated, so a drag runs at frame rate); its end is the edit, and a refused end
puts the run back in the document's setup
(:meth:`~sandbox.session.document.Document.restore`).  A drag's offset is measured on
the document's own setup at the time shown, so a moving object's trajectory shifts.

A setup built in code has no document: there these edit the setup itself, the
only source there is (a gain checked by :func:`~sandbox.session.inputs.checked_gain`).
Every path ends in :meth:`~sandbox.session.host.Host.adopt`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any, Protocol

import numpy as np

from sandbox.core.controllers import CONTROLLERS
from sandbox.session import authoring as a
from sandbox.session import commands as c
from sandbox.session import live_edits as editing
from sandbox.session.document import SHOWN, Document
from sandbox.session.host import CONTROLLER, GAIN, GAINS, MOVE, Host
from sandbox.session.inputs import checked_gain, gain_refusal
from sandbox.session.loader import Loaded
from sandbox.session.notices import Notice
from sandbox.sim.engine import Setup

__all__ = [
    "Live",
    "clamp",
    "move_obstacle",
    "move_robot_start",
    "move_target",
    "reset_gains",
    "set_controller",
    "set_gain",
    "theorem_gains",
]


class Live(Host, Protocol):
    """The session as the direct manipulations see it
    (:class:`~sandbox.session.state.SessionState`)."""

    document: Document
    loaded: Loaded | None
    robot: int
    playing: bool
    gains_rev: int
    controller_rev: int


def clamp(setup: Setup, p: tuple[float, ...]) -> np.ndarray:
    """``p`` as a point of ``setup``'s world, inside its bounds (``ValueError`` if not
    ``dim`` finite numbers)."""
    dim = setup.world.dim
    lo, hi = setup.world.bounds
    q = np.asarray(p, dtype=float)[:dim]
    if q.shape != (dim,) or not np.all(np.isfinite(q)):
        raise ValueError(f"bad position {p!r}")
    return np.clip(q, lo, hi)


def _running(live: Live) -> Setup:
    assert live.setup is not None
    return live.setup


def _parts(document: Document) -> tuple[a.Doc, Setup]:
    assert document.data is not None and document.setup is not None
    return document.data, document.setup


def _original(live: Live) -> Mapping[str, Any] | None:
    """The document as loaded or last saved (what *Default gains* goes back to)."""
    return live.loaded.data if live.loaded is not None else None


# -- gains and controller ------------------------------------------------------------


def set_gain(live: Live, cmd: c.SetGain) -> None:
    """Gain ``cmd.name`` of the selected robot and its peers (the robots with its
    controller); refused as *Gain refused* with the gain's bounds and meaning.  The run
    goes on, or restarts at ``t = 0`` when the law's memory holds the gain (the params
    model's ``memory_gains``; :meth:`~sandbox.session.host.Host.adopt`)."""
    live.gains_rev += 1  # the gain controls show the value in force, accepted or not
    if not live.document.editable:
        setup = _running(live)
        params = setup.robots[live.robot].controller_params
        checked = checked_gain(params, cmd.name, cmd.value)
        if isinstance(checked, str):
            live.notify(Notice("Gain refused", checked, "yellow"))
        elif checked != params:
            live.adopt(editing.set_params(setup, live.robot, checked), GAIN)
        return
    document = live.document
    data, setup = _parts(document)
    team = editing.peers(setup, live.robot)
    if all(_holds(setup.robots[i].controller_params.model_dump(), cmd.name, cmd.value)
           for i in team):  # fmt: skip
        return
    new = a.set_gains(data, team, {cmd.name: cmd.value})
    scenario, faults = document.validate(new)
    if scenario is None:  # worded as the gain, its bounds and meaning where it can be
        why = gain_refusal(setup.robots[live.robot].controller_params, cmd.name, cmd.value)
        document.refuse(live, "Gain refused", faults, why or "\n".join(faults[:SHOWN]))
        return
    key = cmd.coalesce_key()  # a run of edits of one gain is one undo step
    document.accept(live, new, scenario, f"gain {cmd.name}", key=key, change=GAIN)


def _holds(gains: Mapping[str, Any], name: str, value: object) -> bool:
    """Gain ``name`` is ``value`` already (a flag is never a number, nor one a flag)."""
    if name not in gains:
        return False
    old = gains[name]
    return isinstance(old, bool) == isinstance(value, bool) and bool(old == value)


def reset_gains(live: Live, cmd: c.ResetGains) -> None:
    """The selected robot's peers back to their gains as loaded (or last saved), or to
    the controller's defaults."""
    setup = _running(live)
    if live.document.editable:
        data, setup = _parts(live.document)
        kind = setup.robots[live.robot].controller.kind
        new = a.set_controllers(data, kind, _original(live), editing.peers(setup, live.robot))
        live.document.commit(live, new, "default gains", change=GAINS)
    else:
        original = live.loaded.setup if live.loaded is not None else None
        live.adopt(editing.reset_gains(setup, original, live.robot), GAINS)
    live.controller_rev += 1  # the boxes show the gains in force, even if unchanged


def theorem_gains(live: Live, cmd: c.TheoremGains) -> None:
    """The selected robot's peers with its controller's gain design; the report (the
    gains set, each condition ✓/✗) is a notice.  ``ValueError`` without a design."""
    document = live.document
    setup = _parts(document)[1] if document.editable else _running(live)
    params, report = editing.design_gains(setup, live.robot)
    if document.editable:
        old = setup.robots[live.robot].controller_params.model_dump(mode="json")
        designed = params.model_dump(mode="json", exclude={"team"})
        changed = {k: v for k, v in designed.items() if v != old.get(k)}
        new = a.set_gains(_parts(document)[0], editing.peers(setup, live.robot), changed)
        if not document.commit(live, new, "theorem gains", change=GAINS):
            return
    else:
        live.adopt(editing.set_params(setup, live.robot, params), GAINS)
    live.notify(Notice("Theorem gains", report, "green"))


def set_controller(live: Live, cmd: c.SetController) -> None:
    """Every robot driven by controller ``cmd.kind``, with its gains as loaded when it
    had that controller, the run restarted at ``t = 0`` from the start state (no law goes
    on from where another left it); refused (*Cannot use …*) where it cannot drive a
    robot (the Controller dropdown offers only the others)."""
    setup = _running(live)
    spec = CONTROLLERS.get(cmd.kind)
    if spec is None:
        raise KeyError(f"unknown controller {cmd.kind!r}")
    if setup.robots and cmd.kind == setup.robots[live.robot].controller.kind:
        return
    title = f"Cannot use {spec.title}"
    if live.document.editable:
        new = a.set_controllers(_parts(live.document)[0], cmd.kind, _original(live))
        label = f"controller {cmd.kind}"
        if not live.document.commit(live, new, label, change=CONTROLLER, title=title):
            live.controller_rev += 1  # the dropdown snaps back
        return
    original = live.loaded.setup if live.loaded is not None else None
    result = editing.switch_controller(setup, original, cmd.kind)
    if isinstance(result, str):
        live.notify(Notice(title, result))
        live.controller_rev += 1  # the dropdown snaps back
    else:
        live.adopt(result, CONTROLLER)


# -- drags -------------------------------------------------------------------------


def move_obstacle(live: Live, cmd: c.MoveObstacle) -> None:
    """Obstacle ``cmd.index`` drawn at ``cmd.position`` now; the end of a drag is an edit."""
    setup = _running(live)
    p = clamp(setup, cmd.position)
    if not (cmd.final and live.document.editable):  # a preview (or a setup built in code)
        world = editing.move_obstacle(setup.world, cmd.index, p, live.t)
        live.adopt(replace(setup, world=world), MOVE)
        return
    data, base = _parts(live.document)
    delta = p - editing.obstacle_position(base.world, cmd.index, live.t)
    label = f"move {live.document.name('obstacles', cmd.index)}"
    _moved(live, a.translate_obstacle(data, cmd.index, delta), label)


def move_target(live: Live, cmd: c.MoveTarget) -> None:
    """Target ``cmd.target_id`` at ``cmd.position`` now (a motion shifted with it)."""
    setup = _running(live)
    p = clamp(setup, cmd.position)
    if not (cmd.final and live.document.editable):
        world = editing.move_target(setup.world, cmd.target_id, p, live.t)
        live.adopt(replace(setup, world=world), MOVE)
        return
    data, base = _parts(live.document)
    target = base.world.targets[cmd.target_id]
    at0 = np.asarray(target.position, dtype=float) + (p - target.at(live.t).position)
    _moved(live, a.move_target(data, cmd.target_id, at0), f"move target {cmd.target_id}")


def move_robot_start(live: Live, cmd: c.MoveRobotStart) -> None:
    """Robot ``cmd.index`` starting at ``cmd.position`` (only while paused: the run
    restarts)."""
    setup = _running(live)
    if live.playing:
        live.notify(Notice("Pause first", "A robot's start can be moved while paused.", "yellow"))
        return
    p = clamp(setup, cmd.position)
    if not (cmd.final and live.document.editable):
        live.adopt(editing.move_robot_start(setup, cmd.index, p), MOVE)
        return
    data, _ = _parts(live.document)
    label = f"move the start of {live.document.name('robots', cmd.index)}"
    _moved(live, a.move_robot_start(data, cmd.index, p), label)


def _moved(live: Live, new: a.Doc, label: str) -> None:
    live.document.commit(live, new, label, change=MOVE)
    live.document.restore(live)  # refused, or a move under the document's rounding
