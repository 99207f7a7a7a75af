"""The simulation engine: fixed step, deterministic, events instead of blow-ups.

Each step, for every group of robots that share a model, a controller and their
parameters (one batch): the world is frozen at ``t`` (:meth:`World.view`), the
controller computes a command, the model integrates it over ``dt`` under a
zero-order hold (see :mod:`sandbox.core.models`), and the engine checks events:

- **collision**: clearance ≤ 0 after the step; that robot stops where it was
  before the step and the collision is recorded;
- **non-finite**: a NaN or infinite command or state never enters the state; the
  run stops with :class:`SimulationError` naming the robot and time;
- **goal reached**: first time within ``goal_tolerance`` of its target;
- **time limit**: the run ends at ``duration`` (or when every robot is done:
  collided, or at rest within tolerance of a static target).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import BaseModel

from sandbox.core.controllers import ControllerSpec
from sandbox.core.geometry import stack_distances
from sandbox.core.models import ModelSpec
from sandbox.core.types import Array, Command, Telemetry
from sandbox.core.world import Limits, World

__all__ = ["Group", "RobotSetup", "Setup", "SimConfig", "Simulation", "SimulationError"]


class SimulationError(RuntimeError):
    """The run cannot continue (e.g. a controller produced NaN)."""


@dataclass(frozen=True)
class RobotSetup:
    """One robot as the engine needs it."""

    id: str
    model: ModelSpec
    model_params: BaseModel
    controller: ControllerSpec
    controller_params: BaseModel
    x0: Array
    target: str


@dataclass(frozen=True)
class SimConfig:
    dt: float = 0.01
    duration: float = 300.0
    goal_tolerance: float = 0.1
    seed: int = 0


@dataclass(frozen=True)
class Setup:
    """Everything a run needs; built from a scenario by :mod:`sandbox.sim.setup`."""

    name: str
    world: World
    robots: tuple[RobotSetup, ...]
    config: SimConfig = field(default_factory=SimConfig)


@dataclass(frozen=True)
class Group:
    """Robots simulated as one batch (indices into ``Setup.robots``)."""

    members: tuple[int, ...]
    model: ModelSpec
    model_params: BaseModel
    controller: ControllerSpec
    controller_params: BaseModel
    targets: tuple[str, ...]

    @property
    def limits(self) -> Limits:
        p = self.model_params
        return Limits(
            getattr(p, "max_speed", None),
            getattr(p, "max_accel", None),
            getattr(p, "max_turn_rate", None),
        )


def group_robots(robots: tuple[RobotSetup, ...]) -> tuple[Group, ...]:
    """Batch robots whose model, controller and parameters are equal."""
    keys: dict[tuple[object, ...], list[int]] = {}
    for i, r in enumerate(robots):
        key = (r.model.kind, r.model_params, r.controller.kind, r.controller_params)
        keys.setdefault(key, []).append(i)
    groups = []
    for members in keys.values():
        r = robots[members[0]]
        groups.append(
            Group(
                tuple(members),
                r.model,
                r.model_params,
                r.controller,
                r.controller_params,
                tuple(robots[i].target for i in members),
            )
        )
    return tuple(groups)


class Simulation:
    """A running simulation: owns its state, advanced by :meth:`step`.

    Nothing is shared between instances.  ``record`` keeps every step's state,
    command and telemetry for the trace (see :mod:`sandbox.sim.trace`).
    """

    def __init__(self, setup: Setup, *, record: bool = True) -> None:
        self.setup = setup
        self.groups = group_robots(setup.robots)
        self.record = record
        self.t = 0.0
        self.steps = 0
        n = len(setup.robots)
        self._target_ids = tuple(r.target for r in setup.robots)
        self._static_target = np.array(
            [setup.world.targets[r.target].motion.is_static for r in setup.robots], dtype=bool
        )
        self.x: list[Array] = [
            np.stack([setup.robots[i].x0 for i in g.members]).astype(float) for g in self.groups
        ]
        self.memory: list[object] = []
        for g, x in zip(self.groups, self.x, strict=True):
            state = g.model.observe(g.model_params, x)
            view = self._view(g, 0.0)
            self.memory.append(g.controller.init(state, view, g.controller_params))
        self.collided = np.zeros(n, dtype=bool)
        self.collision_time = np.full(n, np.nan)
        self.collision_obstacle: list[str | None] = [None] * n
        self.time_to_goal = np.full(n, np.nan)
        self.min_clearance = np.full(n, np.inf)
        self.path_length = np.zeros(n)
        self.max_speed = np.zeros(n)
        self.max_accel = np.zeros(n)
        self.trapped_events = np.zeros(n, dtype=int)
        self.telemetry: list[Telemetry | None] = [None] * len(self.groups)
        self.commands: list[Command | None] = [None] * len(self.groups)
        self.history: list[dict[str, Any]] = []
        self._initial_clearance()
        self._update_goal_times()
        if record:
            self._record()

    # -- queries -------------------------------------------------------------

    def positions(self) -> Array:
        """``(n_robots, dim)`` current positions in setup order."""
        out = np.zeros((len(self.setup.robots), self.setup.world.dim))
        for g, x in zip(self.groups, self.x, strict=True):
            out[list(g.members)] = g.model.observe(g.model_params, x).position
        return out

    def velocities(self) -> Array:
        """``(n_robots, dim)`` current velocities; zero for a robot stopped by a collision."""
        out = np.zeros((len(self.setup.robots), self.setup.world.dim))
        for g, x in zip(self.groups, self.x, strict=True):
            out[list(g.members)] = g.model.observe(g.model_params, x).velocity
        out[self.collided] = 0.0
        return out

    def goals(self) -> Array:
        """``(n_robots, dim)`` each robot's target position now."""
        return self.setup.world.targets_at(self.t, self._target_ids)[0]

    def distances_to_goal(self) -> Array:
        return np.linalg.norm(self.positions() - self.goals(), axis=1)

    def done(self) -> bool:
        """Time is up, or every robot has collided or rests at a static goal."""
        if self.t >= self.setup.config.duration - 1e-9:
            return True
        tol = self.setup.config.goal_tolerance
        speed = np.linalg.norm(self.velocities(), axis=1)
        resting = (self.distances_to_goal() <= tol) & (speed <= tol) & self._static_target
        return bool(np.all(self.collided | resting))

    # -- stepping -------------------------------------------------------------

    def _view(self, g: Group, t: float):
        p = g.model_params
        return self.setup.world.view(
            t,
            g.targets,
            radius=float(getattr(p, "radius", 0.0)),
            sensor_range=float(getattr(p, "sensor_range", np.inf)),
            limits=g.limits,
            dt=self.setup.config.dt,
        )

    def step(self) -> None:
        """Advance every robot by one ``dt``."""
        dt = self.setup.config.dt
        t = self.t
        for gi, g in enumerate(self.groups):
            x = self.x[gi]
            state = g.model.observe(g.model_params, x)
            view = self._view(g, t)
            cmd, memory, tel = g.controller.step(
                state, view, t, g.controller_params, self.memory[gi]
            )
            if not np.all(np.isfinite(cmd.value)):
                bad = g.members[int(np.argmax(~np.all(np.isfinite(cmd.value), axis=1)))]
                raise SimulationError(
                    f"controller {g.controller.kind!r} gave a non-finite command for robot "
                    f"{self.setup.robots[bad].id!r} at t = {t:.3f} s"
                )
            x_new, applied = g.model.step(g.model_params, x, cmd, dt)
            if not np.all(np.isfinite(x_new)):
                bad = g.members[int(np.argmax(~np.all(np.isfinite(x_new), axis=1)))]
                raise SimulationError(
                    f"the state of robot {self.setup.robots[bad].id!r} became non-finite "
                    f"at t = {t:.3f} s"
                )
            idx = np.array(g.members)
            frozen = self.collided[idx]
            x_new[frozen] = x[frozen]
            new_state = g.model.observe(g.model_params, x_new)
            shapes, _, _ = self.setup.world.shapes_at(t + dt)
            radius = float(getattr(g.model_params, "radius", 0.0))
            if shapes:
                cutoff = radius + 1.0
                dist = stack_distances(shapes, new_state.position, cutoff=cutoff).value - radius
                nearest = dist.min(axis=1)
                # Beyond the cutoff a clearance is only a lower bound: make it exact
                # where it would lower the running minimum.
                rough = (nearest >= 1.0) & (nearest < self.min_clearance[idx])
                if np.any(rough):
                    exact = stack_distances(shapes, new_state.position[rough]).value - radius
                    nearest[rough] = exact.min(axis=1)
                self.min_clearance[idx] = np.minimum(self.min_clearance[idx], nearest)
                hit = (nearest <= 0.0) & ~frozen
                for k in np.flatnonzero(hit):
                    r = idx[k]
                    self.collided[r] = True
                    self.collision_time[r] = t + dt
                    self.collision_obstacle[r] = self.setup.world.obstacles[
                        int(np.argmin(dist[k]))
                    ].id
                    x_new[k] = x[k]
            moved = np.linalg.norm(new_state.position - state.position, axis=1)
            self.path_length[idx] += np.where(self.collided[idx] & ~frozen, 0.0, moved)
            speed = g.model.observe(g.model_params, x_new).speed
            self.max_speed[idx] = np.maximum(self.max_speed[idx], speed)
            accel = np.linalg.norm(applied, axis=1)
            self.max_accel[idx] = np.maximum(self.max_accel[idx], np.where(frozen, 0, accel))
            trapped = tel.events.get("trapped")
            if trapped is not None:
                self.trapped_events[idx] += trapped & ~frozen
            self.x[gi] = x_new
            self.memory[gi] = memory
            self.telemetry[gi] = tel
            self.commands[gi] = cmd
        self.steps += 1
        self.t = self.steps * dt
        self._update_goal_times()
        if self.record:
            self._record()

    def run(self, *, progress: object | None = None) -> None:
        """Step until :meth:`done`; ``progress(fraction)`` is called now and then."""
        total = max(1, round(self.setup.config.duration / self.setup.config.dt))
        every = max(1, total // 100)
        while not self.done():
            self.step()
            if callable(progress) and self.steps % every == 0:
                progress(min(1.0, self.steps / total))

    def _update_goal_times(self) -> None:
        d = self.distances_to_goal()
        newly = np.isnan(self.time_to_goal) & (d <= self.setup.config.goal_tolerance)
        self.time_to_goal[newly] = self.t

    def _initial_clearance(self) -> None:
        shapes, _, _ = self.setup.world.shapes_at(self.t)
        if not shapes:
            return
        radii = np.array([float(getattr(r.model_params, "radius", 0.0)) for r in self.setup.robots])
        clear = stack_distances(shapes, self.positions()).value.min(axis=1) - radii
        self.min_clearance = np.minimum(self.min_clearance, clear)

    def _record(self) -> None:
        rows: dict[str, object] = {"t": self.t}
        n = len(self.setup.robots)
        cmds: list[Array | None] = [None] * n
        tels: list[dict[str, object] | None] = [None] * n
        for gi, g in enumerate(self.groups):
            cmd, tel = self.commands[gi], self.telemetry[gi]
            for k, r in enumerate(g.members):
                cmds[r] = None if cmd is None else cmd.value[k].copy()
                tels[r] = None if tel is None else tel.row(k)
        rows["position"] = self.positions()
        rows["velocity"] = self.velocities()
        rows["command"] = cmds
        rows["telemetry"] = tels
        self.history.append(rows)
