"""The Python API behind ``import sandbox``: load, run, analyse, map basins, serve.

Every function takes a scenario as a file path, a built-in scenario's name
(``"ch2_escape_2d"``), a decoded scenario document (a ``dict``) or a validated
:class:`~sandbox.scenario.models.Scenario`.  The numbers are those of the command
line: :func:`simulate`'s ``summary`` is ``run --json``, :func:`analyze` is
``analyze --json`` and :func:`basin` is the map ``basin`` draws.

    >>> import sandbox
    >>> run = sandbox.simulate("round_obstacle")
    >>> run.summary["robots"][0]["reached_goal"]
    True
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sandbox.scenario.models import Scenario
    from sandbox.sim.basin_labels import BasinMap
    from sandbox.sim.engine import Setup, Simulation
    from sandbox.ui.notebook import ServerHandle

__all__ = ["Run", "analyze", "basin", "load_scenario", "serve", "simulate"]


def load_scenario(source: str | os.PathLike[str] | dict[str, Any] | Scenario) -> Scenario:
    """The validated scenario of ``source`` (see the module doc for what it may be).

    Raises:
        ScenarioError: the file is missing or invalid; its message names each fault's
            JSON path, as the command line's does.
    """
    from sandbox.scenario import Scenario, validate_scenario
    from sandbox.scenario import load_scenario as load_file
    from sandbox.scenario.catalog import resolve_scenario

    if isinstance(source, Scenario):
        return source
    if isinstance(source, dict):
        return validate_scenario(source)
    return load_file(resolve_scenario(os.fspath(source)))


def _setup(source: Any, controller: str | None, duration: float | None) -> Setup:
    from sandbox.sim.setup import setup_from_scenario, with_controller

    setup = setup_from_scenario(load_scenario(source), duration=duration)
    return with_controller(setup, controller) if controller else setup


@dataclass(frozen=True)
class Run:
    """A finished run: its ``run --json`` summary and the simulation itself.

    ``simulation`` holds the final state and, with ``record=True``, the trace
    (:func:`sandbox.sim.trace.trace_arrays`).
    """

    summary: dict[str, Any]
    simulation: Simulation


def simulate(
    scenario: str | os.PathLike[str] | dict[str, Any] | Scenario,
    *,
    controller: str | None = None,
    duration: float | None = None,
    record: bool = True,
) -> Run:
    """Run ``scenario`` to its end (``sim.duration``, or ``duration`` seconds).

    Args:
        scenario: what to run (see the module doc).
        controller: every robot switched to this registered controller, with its
            default gains (as ``run --controller``).
        duration: overrides the scenario's ``sim.duration`` (s).
        record: keep the trace of every step.

    Returns:
        The summary (``run --json``) and the simulation.
    """
    from sandbox.sim.engine import Simulation
    from sandbox.sim.trace import summary

    setup = _setup(scenario, controller, duration)
    start = time.perf_counter()
    sim = Simulation(setup, record=record)
    sim.run()
    return Run(summary(sim, time.perf_counter() - start, controller), sim)


def analyze(
    scenario: str | os.PathLike[str] | dict[str, Any] | Scenario, *, robot: str | None = None
) -> dict[str, Any]:
    """``analyze --json`` of one robot (the first by default): its stationary points
    with Theorem 2.2.1's test, ``Pc`` and M (Lemma 2.3.3), and the theorem conditions."""
    from sandbox.report.analysis import analyze_setup

    return analyze_setup(_setup(scenario, None, None), robot)


def basin(
    scenario: str | os.PathLike[str] | dict[str, Any] | Scenario,
    *,
    robot: str | None = None,
    controller: str | None = None,
    grid: int = 64,
    duration: float | None = None,
) -> BasinMap:
    """The basin map of one robot: the outcome of a run from each of ``grid × grid``
    starts at rest (``labels``, indexed ``[iy, ix]`` over ``xs``, ``ys``)."""
    from sandbox.sim.batch import basin_map

    setup = _setup(scenario, None, None)
    return basin_map(setup, robot=robot, controller=controller, grid=grid, duration=duration)


def serve(
    scenario: str | os.PathLike[str] | None = None,
    *,
    host: str = "127.0.0.1",
    port: int = 0,
) -> ServerHandle:
    """Serve the sandbox in the background and return at once (the command
    ``reactive-sandbox serve`` is the blocking form).

    Args:
        scenario: the scenario each new tab opens (``None``: the default one).
        host: the address to bind (the loopback by default).
        port: the port (``0``: a free one).

    Returns:
        A handle with its ``url`` and ``stop()``; in Jupyter it shows the live scene.
    """
    from sandbox.ui.notebook import start_server

    return start_server(None if scenario is None else os.fspath(scenario), host=host, port=port)
