"""The simulation engine: fixed step, deterministic, events instead of blow-ups.

Each step, for every group of robots that share a model, a controller and their
parameters (one batch): the controller sees the world frozen at ``t``
(:class:`~sandbox.core.world.WorldView`), computes a command, the model integrates
it over ``dt`` under a zero-order hold (see :mod:`sandbox.core.robots.models`), and the
engine checks events:

- **collision**: clearance ≤ 0 after the step; that robot stops where it was
  before the step and the collision is recorded;
- **non-finite**: a NaN or infinite command or state never enters the state; the
  run stops with :class:`SimulationError` naming the robot and time;
- **goal reached**: first time within ``goal_tolerance`` of its target, or, with a
  dwell time (``sim.dwell_time``; 2 s for a moving target by default), the start
  of the first stay within tolerance that began after the start and lasted the
  dwell (:class:`~sandbox.sim.stats.RunStats`);
- **time limit**: the run ends at ``duration`` (or when every robot is done:
  collided, or at rest within tolerance of a static target).

The step is lean: the world's obstacles are packed once
(:class:`~sandbox.core.geometry.packed.PackedObstacles`) and only translated when they move,
static goals are looked up once, and the clearances computed for the collision
check after a step are handed to the controller at the next step
(:class:`~sandbox.core.world.KnownClearance`), so each step measures distances once.

:class:`Simulation` owns its state.  Code outside :mod:`sandbox.sim` reads it and
changes it only through :meth:`Simulation.edit`, :meth:`Simulation.restore` and
:meth:`Simulation.subset`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from sandbox.core.compiled import numba_enabled
from sandbox.core.robots.limits import StepUsage
from sandbox.core.rows import row_norm
from sandbox.core.types import Array, BoolArray, Command, RobotState, Telemetry
from sandbox.core.world import KnownClearance, Peers, WorldView
from sandbox.sim import stats_compiled
from sandbox.sim.clearance import clearance_after, collision_cutoff, initial_clearance
from sandbox.sim.groups import Group, RobotSetup, Setup, SimConfig, group_robots, slice_memory
from sandbox.sim.stats import RunStats, dwell_times, with_usage

__all__ = [
    "Group",
    "RobotSetup",
    "Setup",
    "SimConfig",
    "SimSnapshot",
    "Simulation",
    "SimulationError",
    "slice_memory",
]


class SimulationError(RuntimeError):
    """The run cannot continue (e.g. a controller produced NaN)."""


@dataclass(frozen=True)
class SimSnapshot:
    """Everything :meth:`Simulation.restore` needs to continue from a moment."""

    t: float
    steps: int
    x: tuple[Array, ...]
    memory: tuple[object, ...]
    stats: RunStats
    telemetry: tuple[Telemetry | None, ...]
    commands: tuple[Command | None, ...]


class Simulation:
    """A running simulation: owns its state, advanced by :meth:`step`.

    Nothing is shared between instances.  ``record`` keeps every step's state,
    command and telemetry for the trace (see :mod:`sandbox.sim.trace`).  Read
    ``t``, ``steps``, ``groups``, ``x`` (per group), ``memory``, ``telemetry``,
    ``commands`` and the statistics (``collided``, ``time_to_goal``, …); change
    them only through the methods.
    """

    _raw_tel: list[Telemetry | None]
    _used: list[StepUsage | None]
    _merged: list[Telemetry | None] | None

    def __init__(self, setup: Setup, *, record: bool = True) -> None:
        self.record = record
        self.history: list[dict[str, object]] = []
        self.t = 0.0
        self.steps = 0
        self._install(setup)
        n, dim = len(setup.robots), setup.world.dim
        self.x = [
            np.stack([setup.robots[i].x0 for i in g.members]).astype(float) for g in self.groups
        ]
        self.stats = RunStats.empty(n, dwell_times(setup.config.dwell_time, self._static_target))
        self._pos = np.zeros((n, dim))
        self._vel = np.zeros((n, dim))
        self._observe_all()
        self.memory = [self._init_memory(gi) for gi in range(len(self.groups))]
        self.telemetry = [None] * len(self.groups)
        self.commands: list[Command | None] = [None] * len(self.groups)
        initial_clearance(self._placed[0], self._pos, self._radii, self.stats)
        self._update_goals()
        if record:
            self._record()

    @property
    def telemetry(self) -> list[Telemetry | None]:
        """Each group's telemetry of the last step, with the model's usage
        (:func:`~sandbox.sim.stats.with_usage`, merged when first read)."""
        if self._merged is None:
            self._merged = [
                tel if tel is None or used is None else with_usage(tel, used)
                for tel, used in zip(self._raw_tel, self._used, strict=True)
            ]
        return self._merged

    @telemetry.setter
    def telemetry(self, value: list[Telemetry | None]) -> None:
        self._raw_tel = list(value)
        self._used = [None] * len(value)
        self._merged = list(value)

    def events(self, gi: int) -> dict[str, BoolArray]:
        """Group ``gi``'s telemetry events of the last step (cheaper than
        :attr:`telemetry` when only the events are wanted, as after every step)."""
        tel = self._raw_tel[gi]
        return {} if tel is None else tel.events

    # -- set-up ---------------------------------------------------------------

    def _install(self, setup: Setup) -> None:
        """Derive everything the step needs from ``setup`` (once, not per step)."""
        self.setup = setup
        self.groups = group_robots(setup.robots)
        world, cfg = setup.world, setup.config
        self._dt, self._tol = cfg.dt, cfg.goal_tolerance
        self._target_ids = tuple(r.target for r in setup.robots)
        self._static_target = np.array(
            [world.targets[t].motion.is_static for t in self._target_ids], dtype=bool
        )
        self._targets_static = bool(np.all(self._static_target))
        self._goal = world.targets_at(self.t, self._target_ids)[0]
        self._radii = np.array([r.model_params.radius for r in setup.robots], dtype=float)
        self._idx = [np.array(g.members, dtype=np.intp) for g in self.groups]
        self._zeros = [np.zeros((len(g.members), world.dim)) for g in self.groups]
        self._whole = [g.members == tuple(range(len(setup.robots))) for g in self.groups]
        self._placed = world.placed_at(self.t)
        self._known: list[KnownClearance | None] = [None] * len(self.groups)
        self._cutoff = [collision_cutoff(g) for g in self.groups]
        self._resting = np.zeros(len(setup.robots), dtype=bool)
        # Where nothing moves and no peers are needed, a view differs only by t and known.
        fixed = world.static and self._targets_static
        self._fixed = [fixed and not g.controller.needs_peers for g in self.groups]
        self._templates: list[WorldView | None] = [None] * len(self.groups)

    def _init_memory(self, gi: int) -> object:
        g = self.groups[gi]
        return g.controller.init(self._states[gi], self._view(gi, self.t), g.controller_params)

    def _observe_all(self) -> None:
        self._states: list[RobotState] = []
        for g, idx, x in zip(self.groups, self._idx, self.x, strict=True):
            state = g.model.observe(g.model_params, x)
            self._states.append(state)
            self._pos[idx] = state.position
            self._vel[idx] = state.velocity

    # -- queries -------------------------------------------------------------

    @property
    def collided(self) -> BoolArray:
        return self.stats.collided

    @property
    def collision_time(self) -> Array:
        return self.stats.collision_time

    @property
    def collision_obstacle(self) -> list[str | None]:
        return self.stats.collision_obstacle

    @property
    def time_to_goal(self) -> Array:
        return self.stats.time_to_goal

    @property
    def min_clearance(self) -> Array:
        return self.stats.min_clearance

    @property
    def path_length(self) -> Array:
        return self.stats.path_length

    @property
    def max_speed(self) -> Array:
        return self.stats.max_speed

    @property
    def max_accel(self) -> Array:
        return self.stats.max_accel

    @property
    def trapped_events(self) -> npt.NDArray[np.int64]:
        return self.stats.trapped_events

    def positions(self) -> Array:
        """``(n_robots, dim)`` current positions in setup order."""
        return self._pos.copy()

    def velocities(self) -> Array:
        """``(n_robots, dim)`` current velocities; zero for a robot stopped by a collision."""
        out = self._vel.copy()
        out[self.stats.collided] = 0.0
        return out

    def goals(self) -> Array:
        """``(n_robots, dim)`` each robot's target position now."""
        return self._goal.copy()

    def distances_to_goal(self) -> Array:
        return row_norm(self._pos - self._goal)

    def reached(self) -> BoolArray:
        """``(n,)`` robots that have reached their target (:meth:`RunStats.reached`)."""
        return self.stats.reached(self.distances_to_goal() <= self._tol)

    def finished(self) -> BoolArray:
        """``(n,)`` robots that have collided or rest within tolerance of a static goal."""
        return self.stats.collided | self._resting

    def done(self) -> bool:
        """Time is up, or every robot has collided or rests at a static goal."""
        if self.t >= self.setup.config.duration - 1e-9:
            return True
        return bool(np.all(self.finished()))

    def view(self, gi: int) -> WorldView:
        """What group ``gi``'s controller sees now."""
        return self._view(gi, self.t)

    # -- stepping -------------------------------------------------------------

    def _view(self, gi: int, t: float) -> WorldView:
        if self._fixed[gi]:
            fixed = self._templates[gi]
            if fixed is None:
                fixed = self._templates[gi] = self._build_view(gi, t)
            return fixed.at(t, self._known[gi])
        return self._build_view(gi, t)

    def _build_view(self, gi: int, t: float) -> WorldView:
        g, idx = self.groups[gi], self._idx[gi]
        world = self.setup.world
        goals = None
        if self._targets_static:
            goal = self._goal if self._whole[gi] else self._goal[idx]
            goals = (goal, self._zeros[gi], self._zeros[gi])
        peers = None
        if g.controller.needs_peers:
            ids = tuple(r.id for r in self.setup.robots)
            peers = Peers(ids, self._pos.copy(), self.velocities(), self._radii, idx)
        p = g.model_params
        return world.view(
            t,
            g.targets,
            radius=p.radius,
            sensor_range=p.sensor_range,
            limits=p.limits,
            dt=self._dt,
            placed=self._placed,
            goals=goals,
            peers=peers,
            known=self._known[gi],
        )

    def _fail(self, g: Group, bad_rows: Array, what: str, t: float) -> SimulationError:
        bad = g.members[int(np.argmax(~np.all(np.isfinite(bad_rows), axis=1)))]
        rid = self.setup.robots[bad].id
        if what == "command":
            return SimulationError(
                f"controller {g.controller.kind!r} gave a non-finite command for robot "
                f"{rid!r} at t = {t:.3f} s"
            )
        return SimulationError(f"the state of robot {rid!r} became non-finite at t = {t:.3f} s")

    def step(self) -> None:
        """Advance every robot by one ``dt``."""
        dt, t = self._dt, self.t
        t_next = (self.steps + 1) * dt
        world = self.setup.world
        placed = self._placed if world.static else world.placed_at(t_next)
        stats = self.stats
        for gi, g in enumerate(self.groups):
            x, idx, state = self.x[gi], self._idx[gi], self._states[gi]
            cmd, memory, tel = g.controller.step(
                state, self._view(gi, t), t, g.controller_params, self.memory[gi]
            )
            if not np.isfinite(cmd.value).all():
                raise self._fail(g, cmd.value, "command", t)
            x_new, applied = g.model.step(g.model_params, x, cmd, dt)
            if not np.isfinite(x_new).all():
                raise self._fail(g, x_new, "state", t)
            frozen = stats.collided[idx]
            if frozen.any():
                x_new[frozen] = x[frozen]
            new_state = g.model.observe(g.model_params, x_new)
            known = None
            if placed[0].m:
                hit, known = clearance_after(
                    placed[0], new_state.position, radius=g.model_params.radius,
                    reach=self._cutoff[gi], idx=idx, frozen=frozen, stats=stats,
                    t_next=t_next, obstacles=world.obstacles,
                )  # fmt: skip
                if hit is not None:
                    x_new[hit] = x[hit]
                    new_state = g.model.observe(g.model_params, x_new)
                    known = None
            self._known[gi] = known
            used = g.model.usage(g.model_params, x, x_new, applied, dt)
            stats.account(idx, state, new_state, applied, frozen, tel.events.get("trapped"), used)
            self._pos[idx] = new_state.position
            self._vel[idx] = new_state.velocity
            self.x[gi] = x_new
            self._states[gi] = new_state
            self.memory[gi] = memory
            self._raw_tel[gi] = tel
            self._used[gi] = used
            self.commands[gi] = cmd
        self._merged = None
        self._placed = placed
        self.steps += 1
        self.t = self.steps * dt
        self._update_goals()
        if self.record:
            self._record()

    def run(self, *, progress: Callable[[float], object] | None = None) -> None:
        """Step until :meth:`done`; ``progress(fraction)`` is called now and then."""
        total = max(1, round(self.setup.config.duration / self._dt))
        every = max(1, total // 100)
        while not self.done():
            self.step()
            if progress is not None and self.steps % every == 0:
                progress(min(1.0, self.steps / total))

    def _update_goals(self) -> None:
        if not self._targets_static:
            self._goal = self.setup.world.targets_at(self.t, self._target_ids)[0]
        s = self.stats
        if numba_enabled():
            self._resting = stats_compiled.arrive(
                self._pos, self._vel, self._goal, self._tol, self._static_target,
                s.collided, s.dwell, s.time_to_goal, s.inside_since, s.armed, self.t,
            )  # fmt: skip
            return
        d = row_norm(self._pos - self._goal)
        near = d <= self._tol
        self.stats.reach(near, self.t)
        self._resting = near & (row_norm(self._vel) <= self._tol) & self._static_target
        self._resting &= ~self.stats.collided

    def _record(self) -> None:
        n = len(self.setup.robots)
        cmds: list[Array | None] = [None] * n
        tels: list[dict[str, object] | None] = [None] * n
        for gi, g in enumerate(self.groups):
            cmd, tel = self.commands[gi], self.telemetry[gi]
            for k, r in enumerate(g.members):
                cmds[r] = None if cmd is None else cmd.value[k].copy()
                tels[r] = None if tel is None else tel.row(k)
        self.history.append(
            {
                "t": self.t,
                "position": self.positions(),
                "velocity": self.velocities(),
                "command": cmds,
                "telemetry": tels,
            }
        )

    # -- the API for callers that change a running simulation ------------------

    def snapshot(self) -> SimSnapshot:
        """A copy of the state, clock, memories and statistics."""
        return SimSnapshot(
            self.t,
            self.steps,
            tuple(x.copy() for x in self.x),
            tuple(self.memory),
            self.stats.copy(),
            tuple(self.telemetry),
            tuple(self.commands),
        )

    def restore(self, snap: SimSnapshot) -> None:
        """Continue from ``snap`` (taken from this simulation with the same setup)."""
        self.t, self.steps = snap.t, snap.steps
        self.x = [x.copy() for x in snap.x]
        self.memory = list(snap.memory)
        self.stats = snap.stats.copy()
        self.telemetry = list(snap.telemetry)
        self.commands = list(snap.commands)
        self._install(self.setup)
        self._observe_all()
        self._update_goals()

    def edit(self, setup: Setup, *, keep_memory: bool = True) -> None:
        """Continue with ``setup`` (a drag, a gain change, another controller).

        ``setup`` must have the same robots and models (its world, controllers and
        gains may differ); states, clock and statistics carry over.  Controller
        memories are kept when ``keep_memory`` and the batching is unchanged;
        otherwise every controller starts afresh at the current state and time.
        """
        rows = {r: x[k] for g, x in zip(self.groups, self.x, strict=True) for k, r in
                enumerate(g.members)}  # fmt: skip
        old = [(g.members, g.controller.kind) for g in self.groups]
        self._install(setup)
        self.x = [np.stack([rows[r] for r in g.members]).astype(float) for g in self.groups]
        self._observe_all()
        same = old == [(g.members, g.controller.kind) for g in self.groups]
        if not (keep_memory and same):
            self.memory = [self._init_memory(gi) for gi in range(len(self.groups))]
            self.telemetry = [None] * len(self.groups)
            self.commands = [None] * len(self.groups)
        self._update_goals()

    def subset(self, keep: BoolArray) -> Simulation | None:
        """A new simulation continuing only the robots ``keep`` (``None`` if it cannot).

        For batches of one group whose memory is a dataclass of per-robot arrays.
        """
        n = len(self.setup.robots)
        if len(self.groups) != 1 or not self._whole[0]:
            return None
        memory = slice_memory(self.memory[0], keep, n)
        if memory is None:
            return None
        x = self.x[0]
        robots = tuple(replace(self.setup.robots[i], x0=x[i].copy()) for i in np.flatnonzero(keep))
        new = Simulation(replace(self.setup, robots=robots), record=False)
        new.t, new.steps = self.t, self.steps
        new.memory[0] = memory
        new.stats = self.stats.subset(keep)
        new._install(new.setup)
        new._observe_all()
        new._update_goals()
        return new
