"""One tab's sandbox, with no UI in it: scenario, edited world, simulation, clock.

:class:`SessionState` is owned by its session's loop thread.  Commands
(:mod:`sandbox.session.commands`) change it through :meth:`SessionState.apply`, which
looks each command's handler up in a table by its type; :meth:`SessionState.advance`
runs the simulation for a slice of real time; the renderers read it.  Revision
counters tell renderers what to redraw:

- ``scene_rev``: a new scenario (rebuild everything);
- ``world_rev``: obstacles, targets, gains or robot starts changed (recompute the
  field, level curves and repelling regions);
- ``controller_rev``: the selected robot's controller or gains changed (rebuild the
  gain controls);
- ``reset_rev``: the run restarted (clear trails and plots);
- ``view_rev``: the user asked to frame the camera again;
- ``frame_rev``: a scenario was loaded (frame the camera on it);
- ``choices_rev``: the scenario catalog changed (a file was saved);
- ``gains_rev``: a gain was set or refused (show the values in force in the gain
  controls; between changes the boxes are left to the user's typing).

A scenario loaded from a file is edited only through its document,
:attr:`SessionState.document` (:class:`~sandbox.session.document.Document`), the single
source of truth: authoring commands go to it, the direct manipulations become edits
of it (:mod:`sandbox.session.direct`), and an accepted edit hands the setup derived
from it back here (:meth:`SessionState.adopt`).  So :attr:`SessionState.setup` *is*
``document.setup``, but while a drag previews its object.  A setup built in code has
no document: then the commands edit the setup itself (:mod:`sandbox.session.live_edits`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from sandbox.core.types import Telemetry
from sandbox.session import commands as c
from sandbox.session import direct, docfiles
from sandbox.session import edit_commands as e
from sandbox.session import live_edits as editing
from sandbox.session.document import Document
from sandbox.session.eventlog import RateLimit, step_events
from sandbox.session.host import EDIT, Change
from sandbox.session.loader import Loaded, LoadError, ScenarioChoice, load
from sandbox.session.notices import Notice
from sandbox.session.recordings import PLOT_COLUMNS, Decimating, Trail, plot_rows, telemetry_of
from sandbox.sim.engine import Setup, Simulation, SimulationError

__all__ = ["OVERLAYS", "PLOT_COLUMNS", "SPEEDS", "Notice", "SessionState"]

#: Overlay toggles and their defaults.
OVERLAYS: dict[str, bool] = {
    "composite": True,
    "repulsive": False,
    "attractive": False,
    "telemetry": True,
    "trails": True,
    "sensors": True,
    "regions": True,
    "stationary": True,
    "attraction": True,
    "basin": False,
}
#: Speed multipliers offered (simulated seconds per real second).
SPEEDS: tuple[float, ...] = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


class SessionState:
    """Everything one browser tab simulates; see the module docstring."""

    def __init__(
        self,
        choices: list[ScenarioChoice],
        initial: Path | Loaded | None,
        *,
        workdir: Path | None = None,
    ) -> None:
        self.choices = choices
        self.document = Document(workdir)
        self.loaded: Loaded | None = None
        self._label_of: tuple[Loaded, str | None] | None = None
        self.error: str | None = None
        self.setup: Setup | None = None
        self.sim: Simulation | None = None
        self.playing = False
        self.finished = False
        self.speed = 1.0
        self.effective_speed = 0.0
        self.robot = 0
        self.overlays = dict(OVERLAYS)
        self.scene_rev = self.world_rev = self.controller_rev = self.reset_rev = 0
        self.view_rev = self.frame_rev = self.choices_rev = self.gains_rev = 0
        self.notices: list[Notice] = []
        self._last_notice: tuple[Notice, float] | None = None
        self.events: list[str] = []
        self.plots: list[Decimating] = []
        self.trails: list[Trail] = []
        self.last_command_issued: float | None = None
        #: Wall seconds spent inside ``Simulation.step`` and steps taken (cumulative).
        self.engine_seconds = 0.0
        self.steps_taken = 0
        #: True when the last :meth:`advance` dropped simulated time (CPU-bound).
        self.behind = False
        self._debt = 0.0
        self._limit = RateLimit()
        if isinstance(initial, Loaded):
            self._install(initial)
        elif initial is not None:
            self._load_path(initial)

    # -- queries ---------------------------------------------------------------

    @property
    def dim(self) -> int:
        return self.setup.world.dim if self.setup is not None else 2

    @property
    def t(self) -> float:
        """The simulated time now (0 without a run)."""
        return float(self.sim.t) if self.sim is not None else 0.0

    @property
    def scenario_label(self) -> str | None:
        """The dropdown label of the loaded scenario (looked up once per load)."""
        loaded = self.loaded
        if loaded is None or loaded.path is None:
            return None
        if self._label_of is None or self._label_of[0] is not loaded:
            where = loaded.path.resolve()
            label = next((ch.label for ch in self.choices if ch.path.resolve() == where), None)
            self._label_of = (loaded, label)
        return self._label_of[1]

    def controller_kind(self) -> str | None:
        if self.setup is None or not self.setup.robots:
            return None
        return self.setup.robots[self.robot].controller.kind

    def robot_radius(self, i: int) -> float:
        assert self.setup is not None
        return float(self.setup.robots[i].model_params.radius)

    def telemetry_of(self, i: int) -> tuple[Telemetry, int] | None:
        """``(Telemetry, row)`` of robot ``i`` from the last step, if any."""
        return None if self.sim is None else telemetry_of(self.sim, i)

    def notify(self, notice: Notice) -> None:
        """Queue a toast, dropping a repeat of the same one within 2 s (e.g. per drag step)."""
        now = time.perf_counter()
        if self._last_notice is not None:
            last, when = self._last_notice
            if last == notice and now - when < 2.0:
                return
        self._last_notice = (notice, now)
        self.notices.append(notice)

    # -- loading ---------------------------------------------------------------

    def _load_path(self, path: Path) -> bool:
        try:
            loaded = load(path)
        except LoadError as exc:
            self.error = exc.markdown()
            self.notify(Notice(f"Cannot load {path.name}", "; ".join(exc.faults[:3])))
            return False
        self._install(loaded)
        return True

    def _install(self, loaded: Loaded) -> None:
        self.loaded = loaded
        self.error = None
        self.document.reset(loaded)
        self.setup = loaded.setup  # the document's setup, when it has one
        self.robot = 0
        self.playing = False
        self.scene_rev += 1
        self.frame_rev += 1
        self.world_rev += 1
        self.controller_rev += 1
        self._restart()

    def show(self, loaded: Loaded) -> None:
        """Show ``loaded`` (an uploaded scenario) in place of the current one."""
        self._install(loaded)

    def _restart(self) -> None:
        assert self.setup is not None
        self.sim = Simulation(self.setup, record=False)
        self.finished = False
        self._debt = 0.0
        self.events = []
        self._limit = RateLimit()
        self.reset_rev += 1
        lo, hi = self.setup.world.bounds
        span = float(np.max(np.asarray(hi) - np.asarray(lo)))
        n = len(self.setup.robots)
        self.plots = [Decimating(len(PLOT_COLUMNS)) for _ in range(n)]
        self.trails = [Trail(self.dim, min_step=span / 2000.0) for _ in range(n)]
        self.sample()

    # -- commands --------------------------------------------------------------

    def apply(self, command: c.Command) -> None:
        """Apply one command (unknown or inapplicable ones become notices)."""
        self.last_command_issued = command.issued
        kind = type(command)
        handler = next((_HANDLERS[k] for k in kind.__mro__ if k in _HANDLERS), None)
        if handler is None:
            self.notify(Notice(kind.__name__, f"unknown command {command!r}"))
            return
        if (self.setup is None or self.sim is None) and kind not in _WITHOUT_SCENARIO:
            return
        try:
            handler(self, command)
        except (ValueError, KeyError, IndexError, SimulationError) as exc:
            self.notify(Notice(kind.__name__, str(exc)))

    def _load_scenario(self, cmd: c.LoadScenario) -> None:
        choice = next((ch for ch in self.choices if ch.label == cmd.label), None)
        if choice is None:
            self.notify(Notice("Unknown scenario", cmd.label))
        else:
            self._load_path(choice.path)

    def _set_speed(self, cmd: c.SetSpeed) -> None:
        self.speed = float(np.clip(cmd.multiplier, 0.1, 100.0))

    def _reset_view(self, cmd: c.ResetView) -> None:
        self.view_rev += 1

    def _set_overlay(self, cmd: c.SetOverlay) -> None:
        if cmd.name in self.overlays:
            self.overlays[cmd.name] = bool(cmd.on)

    def _refused(self, cmd: c.Refused) -> None:
        self.notify(Notice("Input refused", cmd.message, "yellow"))

    def _toggle_play(self, cmd: c.TogglePlay) -> None:
        (self._pause if self.playing else self._play)(cmd)

    def _play(self, cmd: c.Command) -> None:
        if self.finished:
            self._restart()
        self.playing = True

    def _pause(self, cmd: c.Command) -> None:
        self.playing = False

    def _step(self, cmd: c.Step) -> None:
        self.playing = False
        for _ in range(max(1, cmd.count)):
            self._step_once()
        self.sample()

    def _reset(self, cmd: c.Reset) -> None:
        self.playing = False
        self._restart()

    def _select_robot(self, cmd: c.SelectRobot) -> None:
        assert self.setup is not None
        if not 0 <= cmd.index < len(self.setup.robots):
            raise IndexError(f"no robot {cmd.index}")
        self.robot = cmd.index
        self.world_rev += 1
        self.controller_rev += 1

    def _edit(self, cmd: e.EditCommand) -> None:
        self.document.apply(self, cmd)

    # -- continuing the run in an edited setup --------------------------------------------

    def adopt(self, setup: Setup, change: Change = EDIT) -> None:
        """Continue in ``setup``, the document's after an accepted edit (see :class:`Change`).

        With the same robots (ids, models, starts) and laws the run goes on (:meth:`_swap`);
        otherwise it restarts at ``t = 0``, with a notice after another controller or a
        gain its memory holds (:func:`~sandbox.session.live_edits.restart_reason`).
        """
        old, begun = self.setup, self.t > 0.0
        why = editing.restart_reason(old, setup) if old is not None else None
        same = old is not None and self.sim is not None and editing.same_robots(old, setup)
        if same and why is None:
            self._swap(setup, keep=change.keep_memory)
        else:
            self.setup = setup
            self._restart()
            self.world_rev += 1
            if why is not None and begun:
                self.notify(Notice("Restarted at t = 0", f"restarted at t = 0: {why}", "blue"))
        self.robot = min(self.robot, max(0, len(setup.robots) - 1))
        if change.controls:
            self.controller_rev += 1
        if change.structural:
            self.scene_rev += 1

    def _swap(self, setup: Setup, *, keep: bool) -> None:
        """Continue the run in an edited setup, keeping the robots' states (``keep``: and
        the controllers' memory)."""
        assert self.sim is not None
        self.setup = setup
        self.sim = editing.rebuild(self.sim, setup, keep_memory=keep)
        # Time up: still finished (Play restarts it); all at rest: it goes on (a moved goal).
        self.finished = self.sim.t >= setup.config.duration - 1e-9
        self.world_rev += 1

    # -- running ---------------------------------------------------------------

    def _step_once(self) -> None:
        sim = self.sim
        assert sim is not None and self.setup is not None
        collided = sim.collided.copy()
        reached = np.isfinite(sim.time_to_goal)
        start = time.perf_counter()
        try:
            sim.step()
        except SimulationError as exc:
            self.engine_seconds += time.perf_counter() - start
            self.playing = False
            self.notify(Notice("Simulation stopped", str(exc)))
            self.events.append(f"t = {sim.t:.2f} s: stopped ({exc})")
            return
        self.engine_seconds += time.perf_counter() - start
        self.steps_taken += 1
        ids = [r.id for r in self.setup.robots]
        self.events.extend(step_events(sim, ids, collided, reached, self._limit))
        if len(self.events) > 200:
            del self.events[:100]

    def advance(self, real_dt: float, budget: float) -> int:
        """Simulate ``speed × real_dt`` seconds, spending at most ``budget`` s of wall time.

        Returns the number of steps taken.  Time the CPU cannot keep up with is
        dropped (the run slows down rather than freezing the page).
        """
        if not self.playing or self.sim is None or self.setup is None:
            self.effective_speed = 0.0
            return 0
        dt = self.setup.config.dt
        self._debt = min(self._debt + real_dt * self.speed, self.speed * 0.25 + dt)
        wanted = int(self._debt / dt + 1e-9)
        deadline = time.perf_counter() + budget
        steps = 0
        while steps < wanted and self.playing:
            self._step_once()
            steps += 1
            if time.perf_counter() > deadline:
                break
        self.behind = steps < wanted
        self._debt = 0.0 if self.behind else self._debt - steps * dt
        rate = steps * dt / real_dt if real_dt > 0 else 0.0
        self.effective_speed = 0.8 * self.effective_speed + 0.2 * rate
        if self.sim.done():
            self.playing = False
            self.finished = True
            self.events.append(f"t = {self.sim.t:.2f} s: finished")
        if steps:
            self.sample()
        return steps

    def sample(self) -> None:
        """Record the plot rows and trail points of every robot at the current time."""
        sim, setup = self.sim, self.setup
        if sim is None or setup is None:
            return
        pos = sim.positions()
        for i, row in enumerate(plot_rows(sim, setup)):
            self.plots[i].append(row)
            self.trails[i].append(pos[i])


C = TypeVar("C", bound=c.Command)
_Handler = Callable[[SessionState, Any], None]


def _on(kind: type[C], handler: Callable[[SessionState, C], None]) -> tuple[type[C], _Handler]:
    """A table entry: ``kind``'s handler (statically checked to take a ``kind``)."""
    return kind, handler


#: Each command type's handler; a type not listed goes to its nearest listed base
#: (every authoring command but Save and Upload: :class:`~sandbox.session.document.Document`).
_HANDLERS: dict[type[c.Command], _Handler] = dict(
    [
        _on(c.LoadScenario, SessionState._load_scenario),
        _on(c.SetSpeed, SessionState._set_speed),
        _on(c.ResetView, SessionState._reset_view),
        _on(c.SetOverlay, SessionState._set_overlay),
        _on(c.Refused, SessionState._refused),
        _on(c.TogglePlay, SessionState._toggle_play),
        _on(c.Play, SessionState._play),
        _on(c.Pause, SessionState._pause),
        _on(c.Step, SessionState._step),
        _on(c.Reset, SessionState._reset),
        _on(c.SelectRobot, SessionState._select_robot),
        _on(c.SetGain, direct.set_gain),
        _on(c.ResetGains, direct.reset_gains),
        _on(c.TheoremGains, direct.theorem_gains),
        _on(c.SetController, direct.set_controller),
        _on(c.MoveObstacle, direct.move_obstacle),
        _on(c.MoveTarget, direct.move_target),
        _on(c.MoveRobotStart, direct.move_robot_start),
        _on(e.EditCommand, SessionState._edit),
        _on(e.Save, docfiles.save_document),
        _on(e.Upload, docfiles.upload),
    ]
)
#: The commands that apply with no scenario shown (the others wait for one).
_WITHOUT_SCENARIO: frozenset[type[c.Command]] = frozenset(
    {c.LoadScenario, c.SetSpeed, c.ResetView, c.SetOverlay, c.Refused, e.Upload}
)
