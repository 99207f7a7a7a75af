"""Lemma 2.3.3: Pc (Definition 10) and the region of attraction M = {V < Pc}."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.analysis.attraction import (
    attraction_obstruction,
    centripetal_threshold,
    region_of_attraction,
)
from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary.search import find_stationary_points
from sandbox.core.controllers import get_controller
from sandbox.core.geometry import Circle, Rectangle
from sandbox.core.robots.models import DoubleIntegratorParams, get_model
from sandbox.core.world import Obstacle, Target, World
from sandbox.sim.engine import RobotSetup, Setup, SimConfig, Simulation

BOUNDS = ((-30.0, -30.0), (30.0, 40.0))


def example2():
    return PotentialField.of(
        [Rectangle((0.0, 18.0), (8.0, 6.0))],
        (0.0, 0.0),
        k1=1,
        k2=100,
        D=10,
        radius=0.0,
        bounds=BOUNDS,
    )


def test_threshold_is_the_lowest_local_minimum():
    f = example2()
    res = find_stationary_points(f)
    pc = centripetal_threshold(res.points)
    assert pc == pytest.approx(f.potential(np.array([[0.0, 22.79864859]]))[0], rel=1e-9)
    assert pc == min(p.potential for p in res.local_minima)
    # Saddles have higher P here but never count.
    assert all(p.potential > pc for p in res.points if p.kind == "saddle")


def test_no_local_minimum_gives_none_and_all_free_space():
    f = PotentialField.of(
        [Circle((0.0, 18.0), 3.0)], (0.0, 0.0), k1=1, k2=100, D=10, radius=0.0, bounds=BOUNDS
    )
    res = find_stationary_points(f)
    assert centripetal_threshold(res.points) is None
    roa = region_of_attraction(f, None, resolution=40)
    assert np.array_equal(roa.mask, roa.free)
    assert roa.fraction == 1.0
    assert not roa.free.all()  # the circle itself is not free


def test_mask_is_the_sublevel_set():
    f = example2()
    pc = centripetal_threshold(find_stationary_points(f).points)
    roa = region_of_attraction(f, pc, resolution=(61, 71))
    assert roa.mask.shape == (61, 71)
    x, y = roa.axes
    # Pa alone: inside M iff ‖q‖² < Pc far from the obstacle.
    i, j = np.searchsorted(x, -20.0), np.searchsorted(y, -10.0)
    q = np.array([[x[i], y[j]]])
    assert roa.mask[i, j] == (f.potential(q)[0] < pc)
    assert np.array_equal(roa.mask, (roa.potential < pc) & np.isfinite(roa.potential))
    assert 0.0 < roa.fraction < 1.0
    # A lower threshold shrinks M.
    assert region_of_attraction(f, pc / 2, resolution=(61, 71)).mask.sum() < roa.mask.sum()


def _setup(starts, field, duration=40.0):
    pfm = get_controller("pfm")
    model = get_model("double_integrator")
    world = World(
        dim=2,
        bounds=tuple(np.array(b, float) for b in BOUNDS),
        obstacles=tuple(Obstacle(f"o{i}", s) for i, s in enumerate(field.shapes)),
        targets={"goal": Target("goal", np.array(field.goal, float))},
    )
    params = pfm.params(k1=field.k1, k2=field.k2, D=field.D, xi=3.16)
    robots = tuple(
        RobotSetup(
            f"r{i}",
            model,
            DoubleIntegratorParams(radius=0.0, max_speed=4.0),
            pfm,
            params,
            np.array([*s, 0.0, 0.0]),
            "goal",
        )
        for i, s in enumerate(starts)
    )
    return Setup("roa", world, robots, SimConfig(dt=0.01, duration=duration))


def test_starts_in_m_converge_and_the_trap_lies_outside():
    """The lemma's claim, checked by simulation: every sampled start in M reaches qg."""
    f = example2()
    pc = centripetal_threshold(find_stationary_points(f).points)
    roa = region_of_attraction(f, pc, resolution=(31, 36))
    x, y = roa.axes
    cells = np.argwhere(roa.mask)
    rng = np.random.default_rng(3)
    pick = cells[rng.choice(len(cells), 24, replace=False)]
    starts = [(x[i], y[j]) for i, j in pick]
    trap_start = (0.5, 26.0)  # behind the flat face, above Pc
    assert f.potential(np.array([trap_start]))[0] > pc
    sim = Simulation(_setup([*starts, trap_start], f), record=False)
    sim.run()
    d = sim.distances_to_goal()
    assert np.all(d[:-1] < 0.1), d
    # The start outside M ends at the local minimum q* = (0, 22.7986).
    np.testing.assert_allclose(sim.positions()[-1], [0.0, 22.7986], atol=2e-3)


def test_no_region_when_the_goal_is_in_a_repelling_region():
    """Lemma 2.3.3 needs qg outside every repelling region (qg ∉ Ω̄o)."""

    def field(D, goal=(18.0, 13.5)):
        return PotentialField.of(
            [Circle((10.0, 8.5), 2.5)], goal, D=D, radius=0.5, bounds=((0, 0), (20, 16))
        )

    assert attraction_obstruction(field(1.5)) is None
    clearance = float(np.hypot(8.0, 5.0)) - 2.5 - 0.5  # the goal's clearance, 6.43 m
    assert attraction_obstruction(field(clearance + 1e-6)) is not None
    assert attraction_obstruction(field(clearance - 1e-6)) is None
    why = attraction_obstruction(field(20.0), ["c1"])
    assert why is not None and "c1" in why and "repelling region" in why
    assert "2.3.3" in why
    # With the goal inside the obstacle the message says so.
    inside = attraction_obstruction(field(1.5, goal=(10.0, 8.5)), ["c1"])
    assert inside is not None and "inside" in inside
    # No obstacle: nothing to obstruct.
    assert attraction_obstruction(PotentialField.of([], (0.0, 0.0), D=20.0)) is None
