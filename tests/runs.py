"""Shipped scenarios simulated once per test session, for every test that reads them.

``test_regression`` pins robot positions over the first :data:`STEPS` steps and the
``run --json`` summary of the whole run; ``test_tracking`` reads the same runs of
the Ch. 4 figures, ``test_ch2_scenarios`` those of Ch. 2.  One
:class:`~sandbox.sim.engine.Simulation` (``record=False``, as ``reactive-sandbox
run`` makes it) serves them all: its positions are kept every :data:`EVERY` th step
while it passes the first :data:`STEPS` steps, then it goes on to the end when a
test asks for the finished run.  The scenarios in :data:`RECORDED` also keep every
step's state (``record=True``) for the Ch. 2 tests that read the history; recording
changes no number, which ``test_regression`` checks for them against the traces and
against the ``run --json`` output of the command itself.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sandbox.cli_io import strict_dumps
from sandbox.scenario import load_scenario
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario
from sandbox.sim.trace import summary

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
#: The regression traces: positions every ``EVERY`` th step over the first ``STEPS``.
STEPS, EVERY = 3000, 10
#: Runs that keep their history (``Simulation.history``), read by ``test_ch2_scenarios``.
RECORDED = frozenset({"ch2_escape_2d", "ch2_escape_3d", "ch2_experiment_unicycle"})


@dataclass
class ScenarioRun:
    """One scenario's run, advanced only as far as a test has asked."""

    sim: Simulation
    rows: list[np.ndarray] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rows.append(self.sim.positions())
        while self.sim.steps < STEPS and not self.sim.done():
            self.sim.step()
            if self.sim.steps % EVERY == 0:
                self.rows.append(self.sim.positions())

    def finish(self) -> Simulation:
        self.sim.run()
        return self.sim

    def summary(self) -> dict[str, Any]:
        """The whole run's ``run --json`` summary, as the command prints it."""
        return json.loads(strict_dumps(summary(self.finish(), 0.0)))


class ScenarioRuns:
    """``runs[name]``: the run of ``scenarios/<name>.json``, simulated on first use."""

    def __init__(self) -> None:
        self._runs: dict[str, ScenarioRun] = {}

    def __getitem__(self, name: str) -> ScenarioRun:
        if name not in self._runs:
            setup = setup_from_scenario(load_scenario(SCENARIOS / f"{name}.json"))
            self._runs[name] = ScenarioRun(Simulation(setup, record=name in RECORDED))
        return self._runs[name]
