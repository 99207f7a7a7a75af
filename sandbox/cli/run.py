"""``reactive-sandbox run``, and the loading every command that runs a scenario shares.

A ``SCENARIO`` argument is a file or a built-in scenario's name (``run ch2_escape_2d``
from any folder; :func:`sandbox.scenario.catalog.resolve_scenario`).  ``run`` and
``export`` share :func:`load_run` (``--duration`` and ``--controller`` applied, every
fault a :class:`~sandbox.report.io.UsageError`).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from typing import Any

from sandbox.cli.io import check_out
from sandbox.report.io import Progress, UsageError, describe, strict_dumps

__all__ = ["TRACE_SUFFIXES", "cmd_run", "load_file", "load_run", "not_found_hint", "scenario_arg"]

#: File formats of ``run --out``.
TRACE_SUFFIXES = (".json", ".csv", ".npz")


def load_file(path: str) -> Any:
    from sandbox.scenario import load_scenario
    from sandbox.scenario.catalog import resolve_scenario

    return load_scenario(resolve_scenario(path))


def scenario_arg(text: str) -> str:
    """A ``SCENARIO`` argument: a file, or a built-in scenario's name (``ch2_escape_2d``)."""
    from sandbox.scenario.catalog import resolve_scenario

    return str(resolve_scenario(text))


def not_found_hint(faults: Sequence[str]) -> list[str]:
    """``file not found`` gains a pointer to the built-in names."""
    return [
        f"{f} (nor a built-in scenario: `reactive-sandbox list` shows their names)"
        if f == "file not found"
        else f
        for f in faults
    ]


def _check_duration(duration: float | None, dt: float) -> None:
    """``--duration`` must be finite, > 0 and give at most 10⁷ steps of ``dt``."""
    from sandbox.scenario import MAX_STEPS

    if duration is None:
        return
    if not math.isfinite(duration) or duration <= 0:
        raise UsageError("--duration must be a finite number > 0")
    if duration / dt > MAX_STEPS:
        raise UsageError(
            f"--duration {duration:g} s with dt = {dt:g} s gives more than {MAX_STEPS:.0e} steps"
        )


def _robot_names(setup: Any) -> str:
    ids = [r.id for r in setup.robots]
    return ", ".join(ids[:5]) + (f" and {len(ids) - 5} more" if len(ids) > 5 else "")


def _nonfinite(result: dict[str, Any]) -> str | None:
    """The first robot whose figures went non-finite, described; ``None`` if none."""
    for r in result["robots"]:
        for key in ("final_distance", "path_length", "max_speed", "max_accel"):
            value = r.get(key)
            if isinstance(value, float) and not math.isfinite(value):
                return f"robot {r['id']!r}: {key} became {value}"
    return None


def load_run(args: argparse.Namespace) -> tuple[Any, Any]:
    """``(scenario, setup)`` of ``args.scenario`` with ``--duration`` and ``--controller``
    applied; every fault a :class:`UsageError` (``run`` and ``export`` share it)."""
    from sandbox.sim.setup import setup_from_scenario, with_controller

    scenario = load_file(args.scenario)
    _check_duration(args.duration, scenario.sim.dt)
    try:
        setup = setup_from_scenario(scenario, duration=args.duration)
    except (ValueError, ArithmeticError) as e:
        raise UsageError(f"cannot set up the run: {describe(e)}") from None
    if args.controller:
        try:
            setup = with_controller(setup, args.controller)
        except (KeyError, ValueError) as e:
            raise UsageError(str(e).strip("'\"")) from None
    return scenario, setup


def cmd_run(args: argparse.Namespace) -> int:
    from sandbox.sim.engine import Simulation, SimulationError
    from sandbox.sim.trace import summary, write_trace

    out = check_out(args.out, TRACE_SUFFIXES)
    _, setup = load_run(args)
    start = time.perf_counter()
    bar = Progress(f"run {setup.name}", enabled=not args.json)
    sim = None
    try:
        sim = Simulation(setup, record=out is not None)
        bar(0.0)  # at once: the engine reports every 1 % of the steps
        sim.run(progress=bar)
    except SimulationError as e:
        bar.close()
        print(f"error: {e}", file=sys.stderr)
        return 1
    except MemoryError:
        bar.close()
        raise UsageError(
            f"the run of {len(setup.robots)} robots among {len(setup.world.obstacles)} "
            "obstacles needs more memory than is available"
            + (" (a trace is kept in memory for --out)" if out is not None else "")
        ) from None
    except Exception as e:  # a numeric failure inside a controller or model
        bar.close()
        t = 0.0 if sim is None else sim.t
        print(
            f"error: the run failed at t = {t:.3f} s (robots {_robot_names(setup)}): {describe(e)}",
            file=sys.stderr,
        )
        return 1
    bar.close()
    wall = time.perf_counter() - start
    result = summary(sim, wall, args.controller)
    broken = _nonfinite(result)
    if broken is not None:
        print(f"error: the run went non-finite by t = {sim.t:.3f} s: {broken}", file=sys.stderr)
        return 1
    if out is not None:
        try:
            write_trace(sim, out)
        except OSError as e:
            raise UsageError(f"cannot write {out}: {e.strerror or e}") from None
    if args.json:
        print(strict_dumps(result))
    else:
        print(f"{result['scenario']}: {result['sim_time']:.2f} s simulated in {wall:.2f} s")
        for r in result["robots"]:
            status = (
                "collided"
                if r["collided"]
                else ("reached goal" if r["reached_goal"] else "did not reach goal")
            )
            print(
                f"  {r['id']}: {status}; final distance {r['final_distance']:.3f} m, "
                f"path {r['path_length']:.1f} m, max speed {r['max_speed']:.2f} m/s, "
                f"trapped {r['trapped_events']}×"
            )
    if args.check and not all(r["reached_goal"] for r in result["robots"]):
        return 1
    return 0
