"""Basin maps: the outcome of a grid of start points, simulated as one batch.

:func:`basin_map` takes one robot of a :class:`~sandbox.sim.engine.Setup`, puts a
copy of it at rest at every cell centre of a ``grid × grid`` lattice over the
workspace bounds (3-D: the plane ``z = z0`` of the robot's start), and runs all of
them through :class:`~sandbox.sim.engine.Simulation` at once: the copies differ
only in ``x0``, so the engine steps them as one numpy batch (``record=False``).

Every start gets a label (:data:`LABELS`):

- ``blocked``: the start is inside (or touching) an obstacle; not simulated;
- ``reached``: within ``goal_tolerance`` of the goal at the end;
- ``collided``: the engine recorded a collision;
- ``trapped``: off the goal, within ``trap_tolerance`` of a local minimum of the
  field (which one: ``trap``), at rest or not: robots chattering around a kink
  minimum (a sharp concave corner, see :mod:`sandbox.core.analysis.stationary`)
  never come to rest under the engine's zero-order hold;
- ``stalled``: at rest (speed ≤ ``0.1·goal_tolerance``) off the goal and away from
  every known local minimum;
- ``timeout``: still moving, away from the goal and the minima, when the time ran
  out.

The local minima come from :func:`sandbox.core.analysis.stationary.find_stationary_points`
on the field the robot sees (its goal, radius and gains ``k1, k2, D``; pfm's
defaults for controllers without them).

**Speed.**  Robots that are done in the engine's sense (collided, or at rest
within tolerance of a static goal) are dropped from the batch every
``compact_every`` steps once they are an eighth of it: the batch is rebuilt from
the current states with the controller memory sliced row-wise (only for memories
that are dataclasses of per-robot arrays; otherwise nothing is dropped).  The
engine's per-robot Python loops (``Simulation.goals()``, the ``static`` list in
``Simulation.done()``, ``World.view`` building goals per target id) are replaced
in :class:`BatchSimulation` by per-target vectorised versions with the same
results.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary import find_stationary_points
from sandbox.core.controllers import get_controller
from sandbox.core.geometry import stack_distances
from sandbox.core.types import Array, BoolArray
from sandbox.core.world import WorldView
from sandbox.sim.engine import Group, RobotSetup, Setup, Simulation

__all__ = [
    "LABELS",
    "BasinMap",
    "BatchSimulation",
    "basin_map",
    "basin_setup",
    "field_for_robot",
    "robot_index",
]

IntArray = npt.NDArray[np.int64]

LABELS: tuple[str, ...] = ("reached", "trapped", "stalled", "collided", "timeout", "blocked")
REACHED, TRAPPED, STALLED, COLLIDED, TIMEOUT, BLOCKED = range(len(LABELS))

#: Gains used for the field of controllers that have no ``k1``, ``k2``, ``D``.
PFM_DEFAULTS = {"k1": 1.0, "k2": 100.0, "D": 1.5}

Progress = Callable[[float], None]


def robot_index(setup: Setup, robot: str | int | None) -> int:
    """Index of robot ``robot`` (id or index; ``None``: the first); ``KeyError`` if unknown."""
    if robot is None:
        if not setup.robots:
            raise KeyError("the scenario has no robot")
        return 0
    if isinstance(robot, int):
        if not 0 <= robot < len(setup.robots):
            raise KeyError(f"robot index {robot} out of range")
        return robot
    for i, r in enumerate(setup.robots):
        if r.id == robot:
            return i
    known = ", ".join(r.id for r in setup.robots)
    raise KeyError(f"unknown robot {robot!r}; robots: {known}")


def field_for_robot(
    setup: Setup, robot: RobotSetup, t: float = 0.0
) -> tuple[PotentialField, tuple[str, ...]]:
    """The Ch. 2 field ``robot`` sees at ``t``, and the gains taken from pfm's defaults.

    Uses the controller's ``k1``, ``k2``, ``D`` where it has them, else pfm's
    (:data:`PFM_DEFAULTS`); the second value names those defaulted.
    """
    p = robot.controller_params
    missing = tuple(n for n in PFM_DEFAULTS if getattr(p, n, None) is None)
    gains = {n: float(PFM_DEFAULTS[n] if n in missing else getattr(p, n)) for n in PFM_DEFAULTS}
    radius = float(getattr(robot.model_params, "radius", 0.0) or 0.0)
    field = PotentialField.from_world(setup.world, robot.target, radius=radius, t=t, **gains)
    return field, missing


class BatchSimulation(Simulation):
    """:class:`Simulation` with per-target (not per-robot) goal look-ups.

    Same results as the base class; only the Python loops over robots that the
    base class runs every step are replaced by loops over distinct target ids.
    """

    def _targets(self) -> tuple[list[str], IntArray, BoolArray]:
        cache = getattr(self, "_target_cache", None)
        if cache is None:
            ids = sorted({r.target for r in self.setup.robots})
            index = {tid: k for k, tid in enumerate(ids)}
            idx = np.array([index[r.target] for r in self.setup.robots], dtype=np.int64)
            static = np.array([self.setup.world.targets[t].motion.is_static for t in ids])
            cache = (ids, idx, static[idx])
            self._target_cache = cache
        return cache

    def goals(self) -> Array:
        ids, idx, _ = self._targets()
        w = self.setup.world
        per_target = np.array([w.targets[t].at(self.t).position for t in ids], dtype=float)
        return per_target[idx]

    def done(self) -> bool:
        if self.t >= self.setup.config.duration - 1e-9:
            return True
        return bool(np.all(self.finished()))

    def finished(self) -> BoolArray:
        """``(n,)`` robots done in :meth:`Simulation.done`'s sense."""
        _, _, static = self._targets()
        tol = self.setup.config.goal_tolerance
        speed = np.linalg.norm(self.velocities(), axis=1)
        resting = (self.distances_to_goal() <= tol) & (speed <= tol) & static
        return self.collided | resting

    def _view(self, g: Group, t: float) -> WorldView:
        views: dict[int, tuple[tuple[str, ...], IntArray]] | None
        views = getattr(self, "_view_index", None)
        if views is None:
            views = {}
            self._view_index = views
        key = id(g)
        if key not in views:
            ids = tuple(sorted(set(g.targets)))
            index = {tid: k for k, tid in enumerate(ids)}
            views[key] = (ids, np.array([index[tid] for tid in g.targets], dtype=np.int64))
        ids, idx = views[key]
        p = g.model_params
        view = self.setup.world.view(
            t,
            ids,
            radius=float(getattr(p, "radius", 0.0)),
            sensor_range=float(getattr(p, "sensor_range", np.inf)),
            limits=g.limits,
        )
        if len(ids) == 1:
            n = idx.size
            return replace(
                view,
                goal=np.repeat(view.goal, n, axis=0),
                goal_velocity=np.repeat(view.goal_velocity, n, axis=0),
                goal_accel=np.repeat(view.goal_accel, n, axis=0),
            )
        return replace(
            view,
            goal=view.goal[idx],
            goal_velocity=view.goal_velocity[idx],
            goal_accel=view.goal_accel[idx],
        )


@dataclass(frozen=True)
class BasinMap:
    """Outcome per start cell.  Arrays are ``(ny, nx)``: row ``j`` is ``y = ys[j]``.

    Attributes:
        labels: codes into :data:`LABELS`.
        trap: index into ``minima`` for ``trapped`` cells, else -1.
        time_to_goal: first time within tolerance of the goal (NaN if never).
        final: ``(ny, nx, dim)`` final positions (NaN for blocked cells).
        minima: ``(K, dim)`` local minima used for the ``trapped`` label.
        plane: ``z`` of the start plane in 3-D, else ``None``.
        robot_steps: robot-steps actually simulated; ``wall_time_s`` and
            ``cpu_time_s`` (process CPU time) of the batch.
    """

    scenario: str
    robot: str
    controller: str
    xs: Array
    ys: Array
    plane: float | None
    labels: IntArray
    trap: IntArray
    time_to_goal: Array
    final: Array
    minima: Array
    duration: float
    dt: float
    steps: int
    robot_steps: int
    wall_time_s: float
    trap_tolerance: float
    cpu_time_s: float = math.nan

    @property
    def counts(self) -> dict[str, int]:
        return {name: int(np.count_nonzero(self.labels == k)) for k, name in enumerate(LABELS)}

    def label_names(self) -> list[list[str]]:
        return [[LABELS[int(c)] for c in row] for row in self.labels]

    @property
    def robot_steps_per_s(self) -> float:
        return self.robot_steps / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def to_json(self) -> dict[str, Any]:
        def num(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        return {
            "scenario": self.scenario,
            "robot": self.robot,
            "controller": self.controller,
            "grid": {
                "x": [float(x) for x in self.xs],
                "y": [float(y) for y in self.ys],
                "z": self.plane,
                "rows": "labels[j][i] is the start (x[i], y[j])",
            },
            "label_names": list(LABELS),
            "labels": self.label_names(),
            "trap_index": [[int(k) if k >= 0 else None for k in row] for row in self.trap],
            "time_to_goal": [[num(v) for v in row] for row in self.time_to_goal],
            "local_minima": [[float(c) for c in m] for m in self.minima],
            "trap_tolerance": self.trap_tolerance,
            "counts": self.counts,
            "duration": self.duration,
            "dt": self.dt,
            "steps": self.steps,
            "robot_steps": self.robot_steps,
            "wall_time_s": num(self.wall_time_s),
            "cpu_time_s": num(self.cpu_time_s),
            "robot_steps_per_s": num(self.robot_steps_per_s),
        }


def _start_state(robot: RobotSetup, position: Array, dim: int) -> Array:
    """``robot``'s initial state moved to ``position``, at rest."""
    model = robot.model
    fields = getattr(model.start, "model_fields", {})
    kwargs: dict[str, Any] = {"position": tuple(float(c) for c in position)}
    if "heading" in fields and robot.x0.shape[0] > 2:
        kwargs["heading"] = float(robot.x0[2])
    start = model.start(**kwargs)
    return np.asarray(model.initial_state(robot.model_params, start, dim), dtype=float)


def basin_setup(
    setup: Setup,
    robot: int,
    starts: Array,
    *,
    controller: str | None = None,
    duration: float | None = None,
) -> Setup:
    """A setup with one copy of ``setup.robots[robot]`` at rest at each start.

    ``controller`` replaces the robot's controller kind (default gains);
    ``ValueError`` when it cannot drive the robot.
    """
    base = setup.robots[robot]
    if controller is not None and controller != base.controller.kind:
        spec = get_controller(controller)
        why = spec.incompatibility(base.model.kind, base.model.accepts, setup.world.dim)
        if why is not None:
            raise ValueError(f"robot {base.id}: {why}")
        base = replace(base, controller=spec, controller_params=spec.params())
    dim = setup.world.dim
    robots = tuple(
        replace(base, id=f"{base.id}@{k}", x0=_start_state(base, p, dim))
        for k, p in enumerate(starts)
    )
    config = setup.config if duration is None else replace(setup.config, duration=float(duration))
    return replace(setup, robots=robots, config=config)


def _slice_memory(memory: object, keep: BoolArray, n: int) -> object | None:
    """``memory`` with its per-robot rows ``keep``; ``None`` if it is not sliceable."""
    if not dataclasses.is_dataclass(memory) or isinstance(memory, type):
        return None
    changes = {}
    for f in dataclasses.fields(memory):
        value = getattr(memory, f.name)
        if isinstance(value, np.ndarray) and value.ndim >= 1:
            if value.shape[0] != n:
                return None
            changes[f.name] = value[keep]
        elif isinstance(value, list | tuple | dict):
            return None
    return replace(memory, **changes)  # type: ignore[type-var]


def _compact(sim: BatchSimulation, keep: BoolArray) -> BatchSimulation | None:
    """A new simulation continuing the robots ``keep`` of ``sim`` from its state."""
    n = len(sim.setup.robots)
    if len(sim.groups) != 1 or sim.groups[0].members != tuple(range(n)):
        return None
    memory = _slice_memory(sim.memory[0], keep, n)
    if memory is None:
        return None
    x = sim.x[0]
    robots = tuple(replace(sim.setup.robots[i], x0=x[i].copy()) for i in np.flatnonzero(keep))
    new = BatchSimulation(replace(sim.setup, robots=robots), record=False)
    new.t = sim.t
    new.steps = sim.steps
    new.memory[0] = memory
    for name in (
        "time_to_goal",
        "min_clearance",
        "path_length",
        "max_speed",
        "max_accel",
        "trapped_events",
    ):
        setattr(new, name, getattr(sim, name)[keep].copy())
    return new


def basin_map(
    setup: Setup,
    *,
    robot: str | int | None = None,
    controller: str | None = None,
    grid: int = 64,
    duration: float | None = None,
    minima: Array | None = None,
    trap_tolerance: float | None = None,
    progress: Progress | None = None,
    compact_every: int = 50,
) -> BasinMap:
    """The basin map of one robot (see the module doc).

    Args:
        setup: the scenario's setup; the robot's target must be static for the
            labels to mean what they say (a moving target is labelled at the end).
        robot: robot id or index (default: the first).
        controller: controller kind replacing the robot's (default gains).
        grid: cells per axis (``grid²`` starts).
        duration: simulated seconds per start (default: the scenario's).
        minima: ``(K, dim)`` local minima for ``trapped``; default: computed.
        trap_tolerance: distance to a minimum that counts as trapped there;
            default ``max(0.1·D, goal_tolerance)``.
        progress: called with the fraction of simulated time done.
        compact_every: steps between checks for finished robots to drop (0: never).
    """
    if grid < 1:
        raise ValueError("grid must be >= 1")
    idx = robot_index(setup, robot)
    base = setup.robots[idx]
    world = setup.world
    dim = world.dim
    lo, hi = (np.asarray(b, dtype=float) for b in world.bounds)
    xs = lo[0] + (np.arange(grid) + 0.5) * (hi[0] - lo[0]) / grid
    ys = lo[1] + (np.arange(grid) + 0.5) * (hi[1] - lo[1]) / grid
    gx, gy = np.meshgrid(xs, ys)  # (ny, nx)
    starts = np.zeros((grid * grid, dim))
    starts[:, 0], starts[:, 1] = gx.ravel(), gy.ravel()
    plane = None
    if dim == 3:
        plane = float(base.x0[2])
        starts[:, 2] = plane
    radius = float(getattr(base.model_params, "radius", 0.0) or 0.0)
    shapes, _, _ = world.shapes_at(0.0)
    if shapes:
        clear = stack_distances(shapes, starts, cutoff=radius + 1.0).value.min(axis=1) - radius
    else:
        clear = np.full(starts.shape[0], np.inf)
    free = clear > 0.0
    bsetup = basin_setup(setup, idx, starts[free], controller=controller, duration=duration)
    probe = bsetup.robots[0] if bsetup.robots else base
    spec = get_controller(controller) if controller is not None else probe.controller
    field, _ = field_for_robot(setup, probe)
    if minima is None:
        found = find_stationary_points(field).local_minima
        minima = np.array([p.position for p in found]).reshape(-1, dim)
    minima = np.asarray(minima, dtype=float).reshape(-1, dim)
    cfg = bsetup.config
    if trap_tolerance is None:
        trap_tolerance = max(0.1 * field.D, cfg.goal_tolerance)

    n = len(bsetup.robots)
    final = np.full((n, dim), np.nan)
    speed_end = np.zeros(n)
    collided = np.zeros(n, dtype=bool)
    ttg = np.full(n, np.nan)
    total = max(1, round(cfg.duration / cfg.dt))
    every = max(1, total // 100)
    robot_steps = 0
    start_time, start_cpu = time.perf_counter(), time.process_time()
    if n:
        sim = BatchSimulation(bsetup, record=False)
        alive = np.arange(n)  # setup index of each robot of `sim`
        if progress is not None:
            progress(0.0)
        # The time limit is exact; "every robot finished" (Simulation.done's other
        # case) is checked every `check` steps only: finished robots stay finished.
        check = compact_every if compact_every else 50
        while sim.steps < total:
            sim.step()
            robot_steps += alive.size
            if progress is not None and sim.steps % every == 0:
                progress(min(1.0, sim.steps / total))
            if sim.steps % check == 0:
                fin = sim.finished()
                if fin.all():
                    break
                if compact_every and fin.sum() >= max(1, alive.size // 8):
                    new = _compact(sim, ~fin)
                    if new is not None:
                        _harvest(sim, fin, alive, final, speed_end, collided, ttg)
                        sim, alive = new, alive[~fin]
        _harvest(sim, np.ones(alive.size, dtype=bool), alive, final, speed_end, collided, ttg)
        steps = sim.steps
    else:
        steps = 0
    wall, cpu = time.perf_counter() - start_time, time.process_time() - start_cpu
    if progress is not None:
        progress(1.0)

    goal = np.asarray(world.targets[base.target].at(steps * cfg.dt).position, dtype=float)
    tol = cfg.goal_tolerance
    lab = np.full(n, TIMEOUT, dtype=np.int64)
    trap = np.full(n, -1, dtype=np.int64)
    at_goal = np.linalg.norm(final - goal, axis=1) <= tol
    resting = speed_end <= 0.1 * tol
    if minima.shape[0]:
        dmin = np.linalg.norm(final[:, None, :] - minima[None, :, :], axis=2)
        nearest = dmin.argmin(axis=1)
        near = dmin[np.arange(n), nearest] <= trap_tolerance
    else:
        nearest = np.zeros(n, dtype=np.int64)
        near = np.zeros(n, dtype=bool)
    lab[resting & ~at_goal] = STALLED
    # Near a minimum counts whatever the speed: a robot chattering around a kink
    # minimum (sharp concave corner) is as trapped as one at rest.
    is_trap = ~at_goal & near
    lab[is_trap] = TRAPPED
    trap[is_trap] = nearest[is_trap]
    lab[at_goal] = REACHED
    lab[collided] = COLLIDED

    labels = np.full(grid * grid, BLOCKED, dtype=np.int64)
    labels[free] = lab
    traps = np.full(grid * grid, -1, dtype=np.int64)
    traps[free] = trap
    times = np.full(grid * grid, np.nan)
    times[free] = ttg
    fin_all = np.full((grid * grid, dim), np.nan)
    fin_all[free] = final
    return BasinMap(
        scenario=setup.name,
        robot=base.id,
        controller=spec.kind,
        xs=xs,
        ys=ys,
        plane=plane,
        labels=labels.reshape(grid, grid),
        trap=traps.reshape(grid, grid),
        time_to_goal=times.reshape(grid, grid),
        final=fin_all.reshape(grid, grid, dim),
        minima=minima,
        duration=float(cfg.duration),
        dt=float(cfg.dt),
        steps=int(steps),
        robot_steps=int(robot_steps),
        wall_time_s=wall,
        trap_tolerance=float(trap_tolerance),
        cpu_time_s=cpu,
    )


def _harvest(
    sim: BatchSimulation,
    which: BoolArray,
    alive: IntArray,
    final: Array,
    speed_end: Array,
    collided: Array,
    ttg: Array,
) -> None:
    """Copy the outcome of ``sim``'s robots ``which`` into the per-start arrays."""
    rows = alive[which]
    final[rows] = sim.positions()[which]
    speed_end[rows] = np.linalg.norm(sim.velocities()[which], axis=1)
    collided[rows] = sim.collided[which]
    ttg[rows] = sim.time_to_goal[which]
