"""Run statistics (sandbox/sim/stats.py) as the ``run --json`` summary reports them."""

from __future__ import annotations

from sandbox.core.geometry import Rectangle
from sandbox.sim.engine import Simulation
from sandbox.sim.trace import summary
from tests.engine_util import point_mass_setup


def test_pfm_reports_each_trap_once() -> None:
    """`trapped_events` counts how often the standard law came to rest off the goal."""
    wall = Rectangle((10, 10), (1.0, 8.0), 0.0)
    sim = Simulation(point_mass_setup([(3, 10)], (17, 10), [wall], duration=40), record=False)
    sim.run()
    r = summary(sim, 0.0)["robots"][0]
    assert r["trapped_events"] == 1 and not r["reached_goal"]
