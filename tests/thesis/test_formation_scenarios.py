"""The Ch. 6 scenarios of §6.5: scenario A (one unicycle round a block) and
scenario B (a triangle of three agents through two 300 m corridors), with and
without the moving obstacle of Figs. 6.8–6.9.

Each scenario runs once per module, as a test-only copy at ``dt = 0.5`` s (the
shipped files use 0.2 s): the outcome is the same (scenario B's least obstacle
clearance 3.9 m against 4.7 m at 0.2 s, no contact, the triangle back within 0.1 m
after each corridor; scenario A's unicycle ≥ 9.6 m from the blocks against 10.1 m)
at 2.5 times fewer steps.  Bounds (the thesis gives no numbers; these are
what the shipped scenarios achieve with margin): no agent touches an obstacle or
another agent; within ``FORMATION_BOUND`` of its slot once the leader is 300 m past
a corridor's end; consensus residuals below ``CONSENSUS_BOUND`` under the switching
schedule.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from sandbox.scenario import load_scenario
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
FORMATION_BOUND = 2.0  # m, a 1.4 % of the 140 m wide triangle
CONSENSUS_BOUND = 1e-3  # m
#: Leader y (m) at which each corridor's check window starts and ends: 300–600 m past
#: corridor 1 (y = 6000, before the block at 6925) and 300–900 m past corridor 2.
WINDOWS = ((6300.0, 6600.0), (14300.0, 14900.0))


@dataclass(frozen=True)
class Run:
    t: np.ndarray
    leader: np.ndarray  # (steps, 2)
    q: np.ndarray  # (steps, n, 2)
    formation_error: np.ndarray  # (steps, n)
    consensus: np.ndarray  # (steps, n)
    handoff: np.ndarray  # (steps, n)
    graph: np.ndarray  # (steps,)
    sim: Simulation
    radius: np.ndarray
    obstacle_clearance: dict[str, float]


TEST_DT = 0.5


def _run(name: str) -> Run:
    scenario = load_scenario(SCENARIOS / name)
    scenario = scenario.model_copy(update={"sim": scenario.sim.model_copy(update={"dt": TEST_DT})})
    setup = setup_from_scenario(scenario)
    sim = Simulation(setup, record=False)
    t, lead, q, fe, cr, hr, gr = [], [], [], [], [], [], []
    shapes = setup.world.obstacles
    clear = {o.id: np.inf for o in shapes}
    radius = np.array([r.model_params.radius for r in setup.robots])
    while not sim.done():
        sim.step()
        tel = sim.telemetry[0]
        assert tel is not None
        t.append(sim.t)
        lead.append(sim.goals()[0])
        pos = sim.positions()
        q.append(pos)
        nan = np.full(len(pos), np.nan)
        fe.append(tel.scalars.get("formation_error", nan))
        cr.append(tel.scalars.get("consensus_residual", nan))
        hr.append(tel.scalars.get("handoff_residual", nan))
        gr.append(tel.scalars.get("graph", nan)[0])
        placed, _, _ = setup.world.placed_at(sim.t)
        d = placed.distance(pos).value - radius[:, None]
        for j, o in enumerate(shapes):
            clear[o.id] = min(clear[o.id], float(d[:, j].min()))
    return Run(
        np.array(t), np.array(lead), np.array(q), np.array(fe), np.array(cr),
        np.array(hr), np.array(gr), sim, radius, clear,
    )  # fmt: skip


@pytest.fixture(scope="module")
def scenario_b() -> Run:
    return _run("ch6_fig6_6_formation.json")


@pytest.fixture(scope="module")
def scenario_moving() -> Run:
    return _run("ch6_fig6_9_moving.json")


@pytest.fixture(scope="module")
def scenario_a() -> Run:
    return _run("ch6_fig6_5_single.json")


def _peer_clearance(run: Run) -> float:
    n = run.q.shape[1]
    gaps = [
        np.linalg.norm(run.q[:, i] - run.q[:, j], axis=1).min() - run.radius[i] - run.radius[j]
        for i in range(n)
        for j in range(i + 1, n)
    ]
    return float(min(gaps))


@pytest.mark.parametrize("which", ["scenario_b", "scenario_moving"])
def test_no_agent_touches_an_obstacle_or_another_agent(
    which: str, request: pytest.FixtureRequest
) -> None:
    run: Run = request.getfixturevalue(which)
    assert not run.sim.collided.any()
    assert min(run.obstacle_clearance.values()) > 1.0, run.obstacle_clearance
    assert _peer_clearance(run) > 10.0
    # The small blocks on the leader's path are really met (repelling range D = 20 m).
    assert run.obstacle_clearance["block_mid"] < 20.0
    assert run.obstacle_clearance["block_north"] < 20.0


@pytest.mark.parametrize(
    "which, windows",
    [("scenario_b", WINDOWS), ("scenario_moving", WINDOWS[:1])],  # the mover is met past 14000
)
def test_the_formation_reforms_after_each_corridor(
    which: str, windows: tuple[tuple[float, float], ...], request: pytest.FixtureRequest
) -> None:
    run: Run = request.getfixturevalue(which)
    y = run.leader[:, 1]
    for lo, hi in windows:
        window = (y >= lo) & (y <= hi)
        assert window.any()
        assert run.formation_error[window].max() < FORMATION_BOUND
    # It was really disturbed in between: an agent dodged the block at (1850, 7000).
    assert run.formation_error.max() > 20.0


def test_consensus_under_the_switching_schedule(scenario_b: Run) -> None:
    assert len(np.unique(scenario_b.graph)) > 10  # S(t) switched many times
    assert scenario_b.consensus[-1].max() < CONSENSUS_BOUND
    assert scenario_b.handoff[-1].max() < CONSENSUS_BOUND
    assert scenario_b.consensus[0].max() > 0.1  # the start was off consensus


def test_the_moving_obstacle_is_dodged(scenario_moving: Run, scenario_b: Run) -> None:
    assert 0.0 < scenario_moving.obstacle_clearance["mover"] < 20.0  # inside its range D
    # Past the second corridor the mover pushes the team off its slots; without it not.
    late = scenario_moving.leader[:, 1] > 14300.0
    assert scenario_moving.formation_error[late].max() > 5.0
    assert scenario_b.formation_error[scenario_b.leader[:, 1] > 14300.0][:-100].max() < 2.0


def test_scenario_a_unicycle_reaches_the_end_of_the_leader_path(scenario_a: Run) -> None:
    run = scenario_a
    assert not run.sim.collided.any()
    assert min(run.obstacle_clearance.values()) > 1.0
    assert run.obstacle_clearance["south_block"] < 20.0  # it went round the block
    end = np.array([-2000.0, 10000.0])
    np.testing.assert_allclose(run.leader[-1], end)
    d = np.linalg.norm(run.q[:, 0] - end, axis=1)
    assert d.min() < 1.0  # it drives through the leader's final point (0.04 m)
    # A dynamic unicycle cannot stop (V ≥ δ = 1 m/s): it swings about the end point,
    # within 35 m once it first came within 10 m.
    assert d[np.argmax(d < 10.0) :].max() < 50.0
