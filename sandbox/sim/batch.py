"""Basin maps: the outcome of a grid of start points, simulated as one batch.

:func:`basin_map` takes one robot of a :class:`~sandbox.sim.engine.Setup`, puts a
copy of it at rest at every cell centre of a ``grid × grid`` lattice over the
workspace bounds (3-D: the plane ``z = z0`` of the robot's start), and runs all of
them through :class:`~sandbox.sim.engine.Simulation` at once: the copies differ
only in ``x0``, so the engine steps them as one numpy batch (``record=False``).

Every start gets a label (:data:`LABELS`):

- ``blocked``: the start is inside (or touching) an obstacle; not simulated;
- ``reached``: within ``goal_tolerance`` of the goal at the end (for a target with
  a dwell time, ``sim.dwell_time``: reached by the engine's rule, see
  :class:`~sandbox.sim.stats.RunStats`);
- ``collided``: the engine recorded a collision;
- ``trapped``: off the goal, within ``trap_tolerance`` of a local minimum of the
  field (which one: ``trap``), at rest or not: robots chattering around a kink
  minimum (a sharp concave corner, see :mod:`sandbox.core.analysis.stationary.search`)
  never come to rest under the engine's zero-order hold;
- ``stalled``: at rest (speed ≤ ``0.1·goal_tolerance``) off the goal and away from
  every known local minimum;
- ``timeout``: still moving, away from the goal and the minima, when the time ran
  out.

The local minima come from :func:`sandbox.core.analysis.stationary.search.find_stationary_points`
on the field the robot sees (its goal, radius and the gains ``k1, k2, D`` of
:func:`~sandbox.core.analysis.field.field_gains`; pfm's defaults for controllers
without them).

**Speed.**  Robots that are done in the engine's sense (collided, or at rest
within tolerance of a static goal) are dropped from the batch every
``compact_every`` steps once they are an eighth of it: the batch is rebuilt from
the current states with the controller memory sliced row-wise
(:meth:`~sandbox.sim.engine.Simulation.subset`; only for memories that are
dataclasses of per-robot arrays; otherwise nothing is dropped).

Compaction and harvesting live in :mod:`sandbox.sim.batch_engine` and the labels (:data:`LABELS`, :class:`BasinMap`)
in :mod:`sandbox.sim.basin_labels`; both are re-exported here.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from sandbox.core.analysis.field import FIELD_DEFAULTS, PotentialField, field_gains
from sandbox.core.analysis.stationary.search import find_stationary_points
from sandbox.core.constants import CLEARANCE_REACH
from sandbox.core.controllers import get_controller
from sandbox.core.types import Array
from sandbox.sim.basin_labels import (
    BLOCKED,
    COLLIDED,
    LABELS,
    REACHED,
    STALLED,
    TIMEOUT,
    TRAPPED,
    BasinMap,
    IntArray,
    label_outcomes,
)
from sandbox.sim.batch_engine import compact, harvest
from sandbox.sim.engine import RobotSetup, Setup, Simulation
from sandbox.sim.stats import dwell_times

__all__ = [
    "BLOCKED",
    "COLLIDED",
    "LABELS",
    "PFM_DEFAULTS",
    "REACHED",
    "STALLED",
    "TIMEOUT",
    "TRAPPED",
    "BasinMap",
    "IntArray",
    "basin_map",
    "basin_setup",
    "field_for_robot",
    "robot_index",
]

#: Gains used for the field of controllers that have none (see :func:`field_gains`).
PFM_DEFAULTS = FIELD_DEFAULTS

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

    The gains are the field the controller's spec declares
    (:func:`~sandbox.core.analysis.field.field_gains`; pfm's :data:`PFM_DEFAULTS`
    where it declares none); the second value names those defaulted.
    """
    gains, missing = field_gains(robot.controller_params, robot.controller.kind)
    radius = robot.model_params.radius
    field = PotentialField.from_world(setup.world, robot.target, radius=radius, t=t, **gains)
    return field, missing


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
            field's minima to mean what they say (a moving target is ``reached``
            by the dwell rule).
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
    radius = base.model_params.radius
    packed = world.packed
    if packed.m:
        reach = radius + CLEARANCE_REACH
        clear = packed.distance(starts, cutoff=reach).value.min(axis=1) - radius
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
        sim = Simulation(bsetup, record=False)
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
                    new = compact(sim, ~fin)
                    if new is not None:
                        harvest(sim, fin, alive, final, speed_end, collided, ttg)
                        sim, alive = new, alive[~fin]
        harvest(sim, np.ones(alive.size, dtype=bool), alive, final, speed_end, collided, ttg)
        steps = sim.steps
    else:
        steps = 0
    wall, cpu = time.perf_counter() - start_time, time.process_time() - start_cpu
    if progress is not None:
        progress(1.0)

    goal = np.asarray(world.targets[base.target].at(steps * cfg.dt).position, dtype=float)
    static = np.array([world.targets[base.target].motion.is_static])
    dwelled = np.isfinite(ttg) if dwell_times(cfg.dwell_time, static)[0] > 0 else None
    lab, trap = label_outcomes(
        final, speed_end, collided, goal, cfg.goal_tolerance, minima, float(trap_tolerance),
        dwelled,
    )  # fmt: skip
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
