"""One tab's sandbox, with no UI in it: scenario, edited world, simulation, clock.

:class:`SessionState` is owned by its session's loop thread.  Commands
(:mod:`sandbox.session.commands`) change it through :meth:`SessionState.apply`;
:meth:`SessionState.advance` runs the simulation for a slice of real time; the
renderers read it.  Revision counters tell renderers what to redraw:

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

The scenario document the author edits is :attr:`SessionState.document`
(:class:`~sandbox.session.document.Document`); its accepted edits come back here through
:meth:`SessionState.adopt`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.geometry import stack_distances
from sandbox.core.types import Telemetry
from sandbox.core.world import World
from sandbox.session import commands as c
from sandbox.session import edit_commands as edits
from sandbox.session import live_edits as editing
from sandbox.session.document import DIRECT, Document
from sandbox.session.inputs import gain_refusal
from sandbox.session.loader import Loaded, LoadError, ScenarioChoice, load
from sandbox.session.notices import Notice
from sandbox.session.recordings import Decimating, Trail
from sandbox.sim.engine import Setup, Simulation, SimulationError

__all__ = ["OVERLAYS", "SPEEDS", "Notice", "SessionState"]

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
#: Plot columns per robot.
PLOT_COLUMNS = ("t", "V", "clearance", "speed", "max_speed", "stage", "distance")


@dataclass
class _RateLimit:
    last: dict[tuple[int, str], float] = field(default_factory=dict)

    def allow(self, key: tuple[int, str], t: float, every: float = 1.0) -> bool:
        prev = self.last.get(key)
        if prev is not None and t - prev < every:
            return False
        self.last[key] = t
        return True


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
        self._limit = _RateLimit()
        if isinstance(initial, Loaded):
            self._install(initial)
        elif initial is not None:
            self._load_path(initial)

    # -- queries ---------------------------------------------------------------

    @property
    def dim(self) -> int:
        return self.setup.world.dim if self.setup is not None else 2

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
        if self.sim is None:
            return None
        for gi, g in enumerate(self.sim.groups):
            if i in g.members:
                tel = self.sim.telemetry[gi]
                return None if tel is None else (tel, g.members.index(i))
        return None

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
        except LoadError as e:
            name = path.name.replace("`", "'")
            self.error = f"**Cannot load `{name}`:**\n\n" + "\n".join(
                "- `{}`".format(f.replace("`", "'")) for f in e.faults[:12]
            )  # code spans: shown verbatim, never as HTML
            self.notify(Notice(f"Cannot load {path.name}", "; ".join(e.faults[:3])))
            return False
        self._install(loaded)
        return True

    def _install(self, loaded: Loaded) -> None:
        self.loaded = loaded
        self.error = None
        self.setup = loaded.setup
        self.robot = 0
        self.playing = False
        self.scene_rev += 1
        self.frame_rev += 1
        self.document.reset(loaded)
        self.world_rev += 1
        self.controller_rev += 1
        self._restart()

    def _restart(self) -> None:
        assert self.setup is not None
        self.sim = Simulation(self.setup, record=False)
        self.finished = False
        self._debt = 0.0
        self.events = []
        self._limit = _RateLimit()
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
        if isinstance(command, c.LoadScenario):
            choice = next((ch for ch in self.choices if ch.label == command.label), None)
            if choice is None:
                self.notify(Notice("Unknown scenario", command.label))
            else:
                self._load_path(choice.path)
            return
        if isinstance(command, c.SetSpeed):
            self.speed = float(np.clip(command.multiplier, 0.1, 100.0))
            return
        if isinstance(command, c.ResetView):
            self.view_rev += 1
            return
        if isinstance(command, c.SetOverlay):
            if command.name in self.overlays:
                self.overlays[command.name] = bool(command.on)
            return
        if isinstance(command, c.Refused):
            self.notify(Notice("Input refused", command.message, "yellow"))
            return
        if self.setup is None or self.sim is None:
            return
        try:
            if isinstance(command, edits.EditCommand):
                self.document.apply(self, command)
                return
            self._apply_sim(command)
            if isinstance(command, DIRECT):
                self.document.after_direct(self, command)
        except (ValueError, KeyError, IndexError, SimulationError) as e:
            self.notify(Notice(type(command).__name__, str(e)))

    def _apply_sim(self, command: c.Command) -> None:
        assert self.setup is not None and self.sim is not None
        if isinstance(command, c.TogglePlay):
            command = c.Pause() if self.playing else c.Play()
        if isinstance(command, c.Play):
            if self.finished:
                self._restart()
            self.playing = True
        elif isinstance(command, c.Pause):
            self.playing = False
        elif isinstance(command, c.Step):
            self.playing = False
            for _ in range(max(1, command.count)):
                self._step_once()
            self.sample()
        elif isinstance(command, c.Reset):
            self.playing = False
            self._restart()
        elif isinstance(command, c.SelectRobot):
            if not 0 <= command.index < len(self.setup.robots):
                raise IndexError(f"no robot {command.index}")
            self.robot = command.index
            self.world_rev += 1
            self.controller_rev += 1
        elif isinstance(command, c.SetController):
            self._set_controller(command.kind)
        elif isinstance(command, c.SetGain):
            self._set_gain(command.name, command.value)
        elif isinstance(command, c.ResetGains):
            self._reset_gains()
        elif isinstance(command, c.TheoremGains):
            new, report = editing.theorem_gains(self.setup, self.robot)
            self._swap(setup=new, keep=True)
            self.notify(Notice("Theorem gains", report, "green"))
        elif isinstance(command, c.MoveObstacle):
            world = editing.move_obstacle(
                self.setup.world, command.index, self._clamp(command.position), self.sim.t
            )
            self._swap(world=world)
        elif isinstance(command, c.MoveTarget):
            world = editing.move_target(
                self.setup.world, command.target_id, self._clamp(command.position), self.sim.t
            )
            self._swap(world=world)
        elif isinstance(command, c.MoveRobotStart):
            if self.playing:
                self.notify(
                    Notice("Pause first", "A robot's start can be moved while paused.", "yellow")
                )
                return
            self.setup = editing.move_robot_start(
                self.setup, command.index, self._clamp(command.position)
            )
            self.world_rev += 1
            self._restart()
        else:
            raise ValueError(f"unknown command {command!r}")

    # -- authoring (called by the document) --------------------------------------

    def notify_refusal(self, title: str, body: str) -> None:
        self.notify(Notice(title, body, "yellow"))

    def adopt(self, setup: Setup, *, structural: bool = True) -> None:
        """Continue in ``setup``, an accepted edit of the document.

        With the same robots (ids, models, starts) the run goes on (:meth:`_swap`);
        otherwise it restarts at ``t = 0``.  ``structural``: objects were added,
        removed or reshaped, so the scene is rebuilt (the camera stays).
        """
        old = self.setup
        if old is not None and self.sim is not None and editing.same_robots(old, setup):
            self._swap(setup=setup)
        else:
            self.setup = setup
            self._restart()
            self.world_rev += 1
        self.robot = min(self.robot, max(0, len(setup.robots) - 1))
        self.controller_rev += 1
        if structural:
            self.scene_rev += 1

    def show(self, loaded: Loaded) -> None:
        """Show ``loaded`` (an uploaded scenario) in place of the current one."""
        self._install(loaded)

    def _clamp(self, p: tuple[float, ...]) -> np.ndarray:
        assert self.setup is not None
        lo, hi = self.setup.world.bounds
        q = np.asarray(p, dtype=float)[: self.dim]
        if q.shape != (self.dim,) or not np.all(np.isfinite(q)):
            raise ValueError(f"bad position {p!r}")
        return np.clip(q, lo, hi)

    def _swap(
        self, *, world: World | None = None, setup: Setup | None = None, keep: bool = False
    ) -> None:
        """Continue the run in an edited world/setup, keeping the robots' states."""
        assert self.setup is not None and self.sim is not None
        if setup is None:
            assert world is not None
            setup = replace(self.setup, world=world)
        self.setup = setup
        self.sim = editing.rebuild(self.sim, setup, keep_memory=keep)
        self.finished = False
        self.world_rev += 1

    def _set_controller(self, kind: str) -> None:
        assert self.setup is not None
        if kind == self.controller_kind():
            return
        original = self.loaded.setup if self.loaded is not None else None
        result = editing.switch_controller(self.setup, original, kind)
        if isinstance(result, str):
            self.notify(Notice(f"Cannot use {CONTROLLERS[kind].title}", result))
            self.controller_rev += 1  # the dropdown snaps back
            return
        self._swap(setup=result)
        self.controller_rev += 1

    def _set_gain(self, name: str, value: object) -> None:
        assert self.setup is not None
        why = gain_refusal(self.setup.robots[self.robot].controller_params, name, value)
        self.gains_rev += 1
        if why is not None:  # refused: the gain controls show the value in force again
            self.notify(Notice("Gain refused", why, "yellow"))
            return
        new = editing.set_gain(self.setup, self.robot, name, value)
        if new is not self.setup:
            self._swap(setup=new, keep=True)

    def _reset_gains(self) -> None:
        assert self.setup is not None
        original = self.loaded.setup if self.loaded is not None else None
        self._swap(setup=editing.reset_gains(self.setup, original, self.robot), keep=True)
        self.controller_rev += 1

    # -- running ---------------------------------------------------------------

    def _step_once(self) -> None:
        sim = self.sim
        assert sim is not None and self.setup is not None
        collided = sim.collided.copy()
        reached = np.isfinite(sim.time_to_goal)
        start = time.perf_counter()
        try:
            sim.step()
        except SimulationError as e:
            self.engine_seconds += time.perf_counter() - start
            self.playing = False
            self.notify(Notice("Simulation stopped", str(e)))
            self.events.append(f"t = {sim.t:.2f} s: stopped ({e})")
            return
        self.engine_seconds += time.perf_counter() - start
        self.steps_taken += 1
        # Every step: test with .any() first (flatnonzero costs more when nothing happened).
        ids = [r.id for r in self.setup.robots]
        hit_now = sim.collided & ~collided
        if hit_now.any():
            for i in np.flatnonzero(hit_now):
                hit = sim.collision_obstacle[i]
                self.events.append(f"t = {sim.t:.2f} s: **{ids[i]} collided** with {hit}")
        arrived = np.isfinite(sim.time_to_goal) & ~reached
        if arrived.any():
            for i in np.flatnonzero(arrived):
                self.events.append(f"t = {sim.t:.2f} s: {ids[i]} reached its goal")
        for gi, g in enumerate(sim.groups):
            for name, flags in sim.events(gi).items():
                if not flags.any():
                    continue
                for k in np.flatnonzero(flags):
                    r = g.members[int(k)]
                    if self._limit.allow((r, name), sim.t):
                        label = name.replace("_", " ")
                        self.events.append(f"t = {sim.t:.2f} s: {ids[r]} {label}")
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
        speed = np.linalg.norm(sim.velocities(), axis=1)
        shapes, _, _ = setup.world.shapes_at(sim.t)
        radii = np.array([self.robot_radius(i) for i in range(len(setup.robots))])
        dist = np.linalg.norm(pos - sim.goals(), axis=1)
        if shapes:
            clear = stack_distances(shapes, pos).value.min(axis=1) - radii
        else:
            clear = np.full(len(pos), np.nan)
        for i, r in enumerate(setup.robots):
            tel = self.telemetry_of(i)
            v = float(tel[0].lyapunov[tel[1]]) if tel is not None else np.nan
            stage = float(tel[0].stage[tel[1]]) if tel is not None else np.nan
            bound = r.model_params.limits.max_speed
            near = dist[i]
            if r.controller.tracked is not None and tel is not None:
                scalars = tel[0].scalars
                if r.controller.tracked in scalars:
                    near = float(scalars[r.controller.tracked][tel[1]])
            row = [sim.t, v, clear[i], speed[i], np.nan if bound is None else bound, stage, near]
            self.plots[i].append(np.array(row, dtype=float))
            self.trails[i].append(pos[i])
