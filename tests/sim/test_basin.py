"""Basin maps (sandbox.sim.batch): labels, vectorised batch, compaction, a concave trap."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from sandbox.core.geometry import Circle, Polygon
from sandbox.sim.batch import (
    BLOCKED,
    COLLIDED,
    LABELS,
    REACHED,
    TRAPPED,
    basin_map,
    basin_setup,
    robot_index,
)
from sandbox.sim.engine import Simulation
from tests.engine_util import point_mass_setup

# A U-shaped polygon between the start area (below) and the goal (above), open
# towards the starts: the standard law is caught in the pocket.
U = Polygon(((3, 8), (9, 8), (9, 4), (8, 4), (8, 7), (4, 7), (4, 4), (3, 4)))
GOAL = (6.0, 11.0)
BOUNDS = ((0.0, 0.0), (12.0, 12.0))


def trap_setup(controller="pfm", duration=40.0, dt=0.02, **gains):
    s = point_mass_setup(
        [(6.0, 1.0)], GOAL, [U], controller=controller, duration=duration, bounds=BOUNDS, **gains
    )
    return replace(s, config=replace(s.config, dt=dt))


def test_pfm_basin_of_the_u_trap():
    bm = basin_map(trap_setup("pfm"), grid=8)
    assert bm.labels.shape == (8, 8) and bm.steps == 2000
    counts = bm.counts
    assert sum(counts.values()) == 64
    # Starts inside the polygon are blocked, nothing else.
    xs, ys = np.meshgrid(bm.xs, bm.ys)
    inside = np.array(
        [
            U.distance(np.array([[x, y]])).value[0] - 0.5 <= 0
            for x, y in zip(xs.ravel(), ys.ravel(), strict=True)
        ]
    )
    assert np.array_equal((bm.labels == BLOCKED).ravel(), inside)
    # One local minimum, in the pocket on the axis; trapped starts end there.
    assert bm.minima.shape == (1, 2)
    assert bm.minima[0, 0] == pytest.approx(6.0, abs=1e-9) and 4.0 < bm.minima[0, 1] < 7.0
    trapped = bm.labels == TRAPPED
    assert trapped.sum() >= 8
    assert np.all(bm.trap[trapped] == 0) and np.all(bm.trap[~trapped] == -1)
    assert np.all(np.linalg.norm(bm.final[trapped] - bm.minima[0], axis=1) <= bm.trap_tolerance)
    # Every start above the U (the goal side) reaches the goal.
    assert np.all(bm.labels[bm.ys > 8.5] == REACHED)
    # Starts straight below the pocket are trapped.
    below = (bm.ys < 4.0)[:, None] & (np.abs(bm.xs - 6.0) < 1.5)[None, :]
    assert np.all(bm.labels[below] == TRAPPED)
    assert np.all(np.isfinite(bm.time_to_goal[bm.labels == REACHED]))
    assert np.all(np.isnan(bm.time_to_goal[trapped]))


def test_switching_wins_the_starts_pfm_loses():
    pfm = basin_map(trap_setup("pfm"), grid=8)
    # δ = 3 (above the (2.3.4) bound, as the default is) keeps the escape short.
    sw = basin_map(trap_setup("switching", delta=3.0), grid=8)
    lost = pfm.labels == TRAPPED
    assert lost.sum() >= 8
    assert np.all(sw.labels[lost] == REACHED)
    assert np.all(sw.labels[pfm.labels == REACHED] == REACHED)
    assert sw.counts["reached"] == pfm.counts["reached"] + pfm.counts["trapped"]
    assert sw.controller == "switching"


def test_controller_override_uses_that_controller():
    s = basin_setup(trap_setup("pfm"), 0, np.array([[1.0, 1.0]]), controller="switching")
    assert s.robots[0].controller.kind == "switching"
    with pytest.raises(KeyError):
        basin_setup(trap_setup("pfm"), 0, np.array([[1.0, 1.0]]), controller="nope")


def test_collisions_are_labelled():
    # No damping to speak of and a heavy pull: robots slam into the circle.
    s = point_mass_setup(
        [(1.0, 1.0)],
        (10.0, 10.0),
        [Circle((5.0, 5.0), 1.0)],
        duration=10.0,
        bounds=((0.0, 0.0), (10.0, 10.0)),
        k1=50.0,
        k2=0.01,
        D=0.2,
        xi=0.01,
    )
    s = replace(s, config=replace(s.config, dt=0.05))
    bm = basin_map(s, grid=6)
    assert bm.counts["collided"] >= 1
    assert set(np.unique(bm.labels)) <= set(range(len(LABELS)))
    assert np.all(bm.labels[bm.labels == COLLIDED] == COLLIDED)


def test_compaction_changes_nothing_but_time():
    s = trap_setup("pfm", duration=30.0)
    a = basin_map(s, grid=7, compact_every=25)
    b = basin_map(s, grid=7, compact_every=0)
    assert np.array_equal(a.labels, b.labels)
    # Robots resting at the goal leave the batch early: their final position is
    # where they left, within tolerance of the goal; the others end identically.
    stay = a.labels != REACHED
    np.testing.assert_allclose(a.final[stay], b.final[stay], atol=1e-12)
    assert np.all(np.linalg.norm(a.final[~stay] - GOAL, axis=1) <= 0.1)
    np.testing.assert_allclose(a.time_to_goal, b.time_to_goal)
    assert a.robot_steps < b.robot_steps


def test_batch_matches_the_single_robot_engine():
    s = trap_setup("pfm", duration=10.0)
    starts = np.array([[2.0, 2.0], [6.0, 2.0], [10.5, 9.5]])
    batch = Simulation(basin_setup(s, 0, starts), record=False)
    while not batch.done():
        batch.step()
    for k, p in enumerate(starts):
        single = Simulation(basin_setup(s, 0, p[None, :]), record=False)
        while single.steps < batch.steps:
            single.step()
        np.testing.assert_allclose(single.positions()[0], batch.positions()[k], atol=1e-9)
    np.testing.assert_allclose(batch.goals(), Simulation.goals(batch))


def test_progress_and_json():
    seen = []
    bm = basin_map(trap_setup("pfm", duration=4.0), grid=4, progress=seen.append)
    assert seen[0] == 0.0 and seen[-1] == 1.0
    assert all(b >= a for a, b in itertools.pairwise(seen))
    j = bm.to_json()
    assert len(j["labels"]) == 4 and all(len(r) == 4 for r in j["labels"])
    assert set(j["counts"]) == set(LABELS) and sum(j["counts"].values()) == 16
    assert j["labels"][0][0] in LABELS and j["grid"]["x"] == list(bm.xs)
    assert j["robot_steps"] > 0


def test_robot_index():
    s = trap_setup()
    assert robot_index(s, None) == 0 and robot_index(s, "r0") == 0
    with pytest.raises(KeyError):
        robot_index(s, "zz")
    with pytest.raises(ValueError):
        basin_map(s, grid=0)


def test_everything_blocked_gives_valid_json():
    import json

    s = point_mass_setup(
        [(0.5, 0.5)],
        (9.5, 9.5),
        [Circle((5.0, 5.0), 4.9)],
        duration=1.0,
        bounds=((3.0, 3.0), (7.0, 7.0)),
    )
    bm = basin_map(s, grid=3)
    assert bm.counts["blocked"] == 9 and bm.robot_steps == 0
    json.loads(json.dumps(bm.to_json()), parse_constant=lambda c: pytest.fail(f"non-finite {c}"))
