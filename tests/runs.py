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

The Ch. 5 figures of ``test_polar`` read robot 0 after every step (:class:`Trace`,
for the runs in :data:`TRACED`), and Fig. 5.6 also as a run of 280 s would end: a run
keeps a copy of its statistics when its clock passes each duration of :data:`MARKS`
(the step at which :meth:`~sandbox.sim.engine.Simulation.done` of a run that short
holds, as ``t = steps * dt`` and nothing else reads the duration), so that run is the
first steps of the whole one.  Reading the telemetry changes no number either.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sandbox.report.io import strict_dumps
from sandbox.scenario import load_scenario
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario
from sandbox.sim.stats import RunStats
from sandbox.sim.trace import summary

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
#: The regression traces: positions every ``EVERY`` th step over the first ``STEPS``.
STEPS, EVERY = 3000, 10
#: Runs that keep their history (``Simulation.history``), read by ``test_ch2_scenarios``.
RECORDED = frozenset({"ch2_escape_2d", "ch2_escape_3d", "ch2_experiment_unicycle"})
#: Runs that keep robot 0's :class:`Trace`, with these telemetry scalars (``test_polar``).
TRACED: dict[str, tuple[str, ...]] = {
    "ch5_fig5_5_detour": ("rho_rg",),
    "ch5_fig5_6_sine_target": ("rho_rg",),
}
#: Durations (s) at which a run keeps a copy of its statistics (:meth:`ScenarioRun.at`).
MARKS: dict[str, tuple[float, ...]] = {"ch5_fig5_6_sine_target": (280.0,)}


@dataclass
class Trace:
    """Robot 0 after every step: time, position, velocity, command, stage and scalars."""

    scalars: tuple[str, ...]
    rows: dict[str, list[Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.rows = {k: [] for k in ("t", "p", "v", "cmd", "stage", *self.scalars)}

    def add(self, sim: Simulation) -> None:
        tel, command = sim.telemetry[0], sim.commands[0]
        assert tel is not None and command is not None
        r = self.rows
        r["t"].append(sim.t)
        r["p"].append(sim.positions()[0])
        r["v"].append(sim.velocities()[0])
        r["cmd"].append(command.value[0].copy())
        r["stage"].append(int(tel.stage[0]))
        for k in self.scalars:
            r[k].append(tel.scalars[k][0])

    def arrays(self, steps: int | None = None) -> dict[str, np.ndarray]:
        """The first ``steps`` rows (all by default), one array per quantity."""
        return {k: np.array(v[:steps]) for k, v in self.rows.items()}


@dataclass
class ScenarioRun:
    """One scenario's run, advanced only as far as a test has asked."""

    sim: Simulation
    rows: list[np.ndarray] = field(default_factory=list)
    trace: Trace | None = None
    marks: tuple[float, ...] = ()
    #: ``duration: (steps, statistics)`` as a run of that duration ends.
    stats_at: dict[float, tuple[int, RunStats]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.rows.append(self.sim.positions())
        self._mark()
        while self.sim.steps < STEPS and not self.sim.done():
            self._step()
            if self.sim.steps % EVERY == 0:
                self.rows.append(self.sim.positions())

    def _step(self) -> None:
        self.sim.step()
        if self.trace is not None:
            self.trace.add(self.sim)
        self._mark()

    def _mark(self) -> None:
        for d in self.marks:
            if d not in self.stats_at and self.sim.t >= d - 1e-9:
                self.stats_at[d] = (self.sim.steps, self.sim.stats.copy())

    def finish(self) -> Simulation:
        if self.trace is None and not self.marks:
            self.sim.run()  # the same steps, without the per-step reads
        while not self.sim.done():
            self._step()
        for d in self.marks:  # every robot finished before ``d``: a run that short too
            self.stats_at.setdefault(d, (self.sim.steps, self.sim.stats.copy()))
        return self.sim

    def at(self, duration: float) -> tuple[int, RunStats]:
        """The steps and statistics of the run cut at ``duration`` (one of its marks)."""
        self.finish()
        return self.stats_at[duration]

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
            sim = Simulation(setup, record=name in RECORDED)
            trace = Trace(TRACED[name]) if name in TRACED else None
            self._runs[name] = ScenarioRun(sim, trace=trace, marks=MARKS.get(name, ()))
        return self._runs[name]
