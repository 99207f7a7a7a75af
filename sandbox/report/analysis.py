"""The ``analyze --json`` document of one robot's world: what ``reactive-sandbox
analyze`` prints and the browser's analysis panel shows (data, no drawing).

:func:`analyze_setup` gives stationary points (Definition 4) with Theorem 2.2.1's
curvature test at each, the centripetal threshold ``Pc`` and the region of
attraction ``M`` (Lemma 2.3.3), and the theorem conditions of the robot's
controller and model (:func:`condition_inputs`).  Numbers the analysis cannot use
raise :class:`~sandbox.report.io.UsageError` naming the gains' JSON paths
(:func:`gain_paths`, :func:`check_field_numbers`, :func:`guarded`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from sandbox.core.analysis.attraction import (
    attraction_obstruction,
    centripetal_threshold,
    region_of_attraction,
)
from sandbox.core.analysis.conditions.base import ConditionInputs, check_conditions
from sandbox.core.analysis.curvature import curvature_test
from sandbox.core.analysis.field import field_gain_sources
from sandbox.core.analysis.stationary.search import find_stationary_points
from sandbox.core.types import Array
from sandbox.report.io import Progress, UsageError, describe, memory_ceiling

__all__ = [
    "analyze_setup",
    "check_field_numbers",
    "condition_inputs",
    "field_text",
    "gain_paths",
    "guarded",
]

#: Smallest and largest magnitude of the field's derived numbers (D², k2/D², k1·L², …).
USABLE = (1e-300, 1e300)
#: The field's largest force must exceed the search's tolerance by this factor.
FORCE_MARGIN = 1e3

T = TypeVar("T")


def gain_paths(index: int, controller_params: Any, override: str | None = None) -> dict[str, str]:
    """For ``k1``, ``k2``, ``D``: where the field took it, as a JSON path or a flag."""
    out = {}
    for gain, source in field_gain_sources(controller_params).items():
        if override is not None:
            out[gain] = f"{override} (the default {gain})"
        elif source == "default":
            out[gain] = f"robots[{index}].controller (pfm's default {gain})"
        else:
            out[gain] = f"robots[{index}].controller.{source.split('/')[0]}"
    return out


def check_field_numbers(field: Any, paths: dict[str, str]) -> None:
    """Refuse (exit 2) a field whose derived numbers leave :data:`USABLE`.

    The stationary-point search squares ``D`` and divides by it (Hessians scale as
    ``k2/D²``); ``D = 1e-200`` underflows ``D²`` to 0 and the search divides by zero.
    """
    lo, hi = (float(x) for x in USABLE)
    k1, k2, D = float(field.k1), float(field.k2), float(field.D)
    bounds = np.asarray(field.bounds[1], float) - np.asarray(field.bounds[0], float)
    extent = float(np.linalg.norm(bounds))
    checks = [
        ("D", "D²", D * D),
        ("k2", "k2/D", k2 / D if D > 0 else math.inf),
        ("k2", "k2/D²", k2 / (D * D) if D * D > 0 else math.inf),
        ("k1", "k1·L² (L the diagonal of the bounds)", k1 * extent * extent),
    ]
    for gain, what, value in checks:
        if not (math.isfinite(value) and lo <= abs(value) <= hi):
            raise UsageError(
                f"{paths[gain]}: {field_text(field)} cannot be analysed: "
                f"{what} = {value:g} is outside {lo:g}..{hi:g}"
            )
    # The search calls a point stationary when ‖∇P‖ ≤ 1e-9·(1 + 2k1·L): an absolute
    # floor, so with forces this weak every seed "converges" where it starts.
    gtol = 1e-9 * (1.0 + 2.0 * k1 * extent)
    force = max(2.0 * k1 * extent, k2 / D)
    if force < FORCE_MARGIN * gtol:
        where = ", ".join(dict.fromkeys((paths["k1"], paths["k2"])))
        raise UsageError(
            f"{where}: {field_text(field)} cannot be analysed: the forces (2k1·L = "
            f"{2.0 * k1 * extent:.3g}, k2/D = {k2 / D:.3g}) are below {FORCE_MARGIN:g}× the "
            f"search's tolerance {gtol:.3g}: every point would look stationary"
        )


def field_text(field: Any) -> str:
    """``"k1 = 1, k2 = 100, D = 1.5"``."""
    return f"k1 = {field.k1:g}, k2 = {field.k2:g}, D = {field.D:g}"


def guarded(
    what: str, field: Any, paths: dict[str, str], n_obstacles: int, work: Callable[[], T]
) -> T:
    """Run analysis ``work``; its numeric failures exit 2 naming the gains' paths.

    Memory is capped (:func:`~sandbox.cli.io.memory_ceiling`): an allocation this
    machine cannot hold fails at once and exits 2 naming the obstacle count.
    """
    try:
        with memory_ceiling():
            return work()
    except MemoryError as e:
        raise UsageError(
            f"obstacles: {what} over {n_obstacles} obstacles needs more memory than is "
            f"available ({describe(e)})"
        ) from None
    except (UsageError, KeyboardInterrupt):
        raise
    except Exception as e:
        where = ", ".join(dict.fromkeys(paths.values()))
        raise UsageError(f"{where}: {what} failed for {field_text(field)}: {describe(e)}") from None


def _num(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def _max_speed(motion_at: Any, p0: Array, duration: float) -> float:
    ts = np.linspace(0.0, max(duration, 0.0), 1001)
    speeds = [float(np.linalg.norm(motion_at(float(t), p0).velocity)) for t in ts]
    return max(speeds) if speeds else 0.0


def condition_inputs(setup: Any, index: int) -> ConditionInputs:
    """:class:`ConditionInputs` for robot ``index`` of an engine setup at ``t = 0``."""
    robot = setup.robots[index]
    world = setup.world
    state = robot.model.observe(robot.model_params, np.asarray(robot.x0, float)[None, :])
    gains = {
        k: v for k, v in robot.controller_params.model_dump().items() if isinstance(v, int | float)
    }
    shapes, _, _ = world.shapes_at(0.0)
    target = world.targets[robot.target]
    duration = float(setup.config.duration)
    vg = (
        0.0
        if target.motion.is_static
        else _max_speed(target.motion.at, np.asarray(target.position, float), duration)
    )
    vo = 0.0
    for o in world.obstacles:
        if not o.motion.is_static:
            vo = max(vo, _max_speed(o.motion.at, o.shape.reference, duration))
    lo, hi = (np.asarray(b, float) for b in world.bounds)
    return ConditionInputs(
        controller=robot.controller.kind,
        gains=gains,
        model_kind=robot.model.kind,
        model=robot.model_params.model_dump(),
        shapes=tuple(shapes),
        bounds=(lo, hi),
        goal=np.asarray(target.at(0.0).position, float),
        start=state.position[0].copy(),
        start_velocity=state.velocity[0].copy(),
        target_speed=vg,
        obstacle_speed=vo,
        params=robot.controller_params,
    )


def analyze_setup(setup: Any, robot: str | None = None) -> dict[str, Any]:
    """The ``analyze --json`` document for one robot of an engine setup."""
    from sandbox.sim.batch import field_for_robot, robot_index

    try:
        idx = robot_index(setup, robot)
    except KeyError as e:
        raise UsageError(str(e).strip("'\"")) from None
    r = setup.robots[idx]
    field, defaulted = field_for_robot(setup, r)
    paths = gain_paths(idx, r.controller_params)
    check_field_numbers(field, paths)
    n_obs = len(setup.world.obstacles)
    return guarded(
        "the analysis", field, paths, n_obs, lambda: _analysis(setup, idx, field, defaulted)
    )


def _analysis(setup: Any, idx: int, field: Any, defaulted: tuple[str, ...]) -> dict[str, Any]:
    """The body of :func:`analyze_setup`, once the field's numbers are usable."""
    r = setup.robots[idx]
    bar = Progress(f"stationary points of {setup.name}")
    try:
        search = find_stationary_points(field, progress=bar)
    finally:
        bar.close()
    points = []
    for p in search.points:
        c = curvature_test(p, field.goal)
        points.append(
            {
                "position": [float(x) for x in p.position],
                "kind": p.kind,
                "eigenvalues": [float(x) for x in p.eigenvalues],
                "potential": float(p.potential),
                "kaq": None if c is None else float(c.kaq),
                "krq": None if c is None else float(c.krq),
                "curvature_test": None if c is None else c.verdict,
                "smooth": p.smooth,
                "clearance": float(p.clearance),
                "obstacles": [setup.world.obstacles[i].id for i in p.active],
            }
        )
    pc = centripetal_threshold(search.points)
    names = [o.id for o in setup.world.obstacles]
    reason = attraction_obstruction(field, names)
    roa: dict[str, Any] | None = None
    if reason is None:
        region = region_of_attraction(field, pc)
        roa = {"fraction_of_free_space": region.fraction, "grid": [len(a) for a in region.axes]}
    conditions: list[dict[str, Any]] = []
    conditions_error = None
    try:
        conditions = [c.to_json() for c in check_conditions(condition_inputs(setup, idx))]
    except Exception as e:  # one condition's numerics must not hide the stationary points
        conditions_error = f"the theorem conditions could not be evaluated: {describe(e)}"
    return {
        "scenario": setup.name,
        "robot": r.id,
        "controller": r.controller.kind,
        "field": {
            "goal": [float(x) for x in field.goal],
            "k1": field.k1,
            "k2": field.k2,
            "D": field.D,
            "radius": field.radius,
            "gains_from": r.controller.kind,
            "gain_sources": field_gain_sources(r.controller_params),
            "pfm_defaults": list(defaulted),
        },
        "goal_is_global_minimum": search.goal_is_minimum,
        "stationary_points": points,
        "centripetal_threshold": _num(pc),
        "region_of_attraction": roa,
        "region_of_attraction_reason": reason,
        "conditions": conditions,
        "conditions_error": conditions_error,
        "search": {
            "seeds": search.seeds,
            "iterations": search.iterations,
            "wall_time_s": search.wall_time_s,
        },
    }
