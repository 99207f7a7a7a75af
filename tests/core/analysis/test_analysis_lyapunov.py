"""Lyapunov monitors: rises of V where the lemmas say V cannot rise."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.analysis.lyapunov import (
    MonitorRule,
    find_increases,
    monitor_history,
    monitor_series,
)
from sandbox.core.controllers import get_controller
from sandbox.core.geometry import Circle, Polygon
from sandbox.sim.engine import Simulation
from tests.engine_util import point_mass_setup

U = Polygon(((3, 8), (9, 8), (9, 4), (8, 4), (8, 7), (4, 7), (4, 4), (3, 4)))


def test_pfm_run_has_no_increase():
    # One robot slides past a circle, one is caught in a U whose concave corners are
    # rounded (Definition 14, rf = 2 ≥ D + R): the field is C¹ and V̇ ≤ 0 holds.
    rounded = Polygon(U.vertices, rf=2.0)
    setup = point_mass_setup(
        [(2.0, 1.0), (6.0, 1.0)],
        (6.0, 11.0),
        [Circle((3.5, 6.0), 1.0), rounded],
        duration=15.0,
        bounds=((0, 0), (12, 12)),
    )
    sim = Simulation(setup, record=True)
    sim.run()
    for i in range(2):
        assert monitor_history(sim.history, i, "pfm") == []
        v = np.array([row["telemetry"][i]["lyapunov"] for row in sim.history[1:]])
        assert v[0] - v[-1] > 10.0  # it did descend
    # The same trace with a fake bump is caught: the monitor can fail.
    hist = [dict(row) for row in sim.history]
    k = len(hist) // 2
    tel = [dict(t) for t in hist[k]["telemetry"]]
    tel[0]["lyapunov"] += 1.0
    hist[k] = {**hist[k], "telemetry": tel}
    (inc,) = monitor_history(hist, 0, "pfm")
    assert inc.t_end == pytest.approx(hist[k]["t"])
    assert inc.rise == pytest.approx(1.0, rel=0.05)


def test_sharp_concave_corners_break_the_lemma_numerically():
    # Without rounding, the clearance of the U is a minimum over its edges: P has a
    # kink on the pocket's medial axis (not C², outside Lemma 2.3.3's hypotheses).
    # A robot rocking across it gains energy at the step where it crosses.
    # (The circle nudges the robot off the pocket's symmetry axis, onto the diagonal
    # medial axis of the corner (8, 7).)
    setup = point_mass_setup(
        [(6.0, 1.0)],
        (6.0, 11.0),
        [Circle((3.5, 6.0), 1.0), U],
        duration=8.0,
        bounds=((0, 0), (12, 12)),
    )
    sim = Simulation(setup, record=True)
    sim.run()
    rises = monitor_history(sim.history, 0, "pfm")
    assert rises
    assert all(r.t_end - r.t_start < 0.5 for r in rises)  # isolated steps, not a trend


def test_synthetic_increasing_series():
    t = np.linspace(0.0, 10.0, 101)
    v = np.exp(-t)
    assert find_increases(t, v) == []
    bump = v.copy()
    bump[40:60] += np.linspace(0.0, 0.5, 20)  # a slow creep up from t = 4 to t = 5.9
    (inc,) = find_increases(t, bump, tol=1e-3)
    assert inc.t_start == pytest.approx(t[39]) or inc.t_start == pytest.approx(t[40])
    assert inc.t_end == pytest.approx(t[59])
    assert inc.rise > 0.4
    # Below the tolerance: not reported.
    assert find_increases(t, v + 1e-6 * np.sin(t), tol=1e-3) == []
    # Steadily increasing: one interval from the start to the end.
    (inc,) = find_increases(t, t.copy())
    assert (inc.t_start, inc.t_end) == (0.0, 10.0)


def test_required_mask_and_floor():
    t = np.arange(10.0)
    v = np.array([5, 4, 3, 4, 5, 4, 3, 2, 3, 4], float)
    assert len(find_increases(t, v, tol=0.1)) == 2
    req = np.array([1, 1, 1, 0, 0, 1, 1, 1, 1, 1], bool)
    (inc,) = find_increases(t, v, required=req, tol=0.1)
    assert (inc.t_start, inc.t_end) == (7.0, 9.0)
    # Rises that stay under the floor are allowed.
    assert find_increases(t, v, required=req, tol=0.1, floor=4.5) == []
    assert len(find_increases(t, v, required=req, tol=0.1, floor=3.5)) == 1


def test_switching_rules_by_stage():
    stages = ["A", "A", "A", "B", "B", "B", "B", "A", "A"]
    t = np.arange(len(stages), dtype=float)
    V = np.array([10, 9, 8, 8.5, 9.0, 9.5, 9.0, 7, 6.5])  # V rises in B: allowed
    VT = np.array([np.nan, np.nan, np.nan, 0.1, 0.08, 0.06, 0.05, np.nan, np.nan])
    rules = get_controller("switching").monitors
    assert monitor_series(t, stages, {"lyapunov": V, "VT": VT}, rules) == []
    V_bad = V.copy()
    V_bad[8] = 7.5  # a rise in the second stage A
    (inc,) = monitor_series(t, stages, {"lyapunov": V_bad, "VT": VT}, rules)
    assert inc.quantity == "lyapunov" and inc.stage == "A" and inc.t_end == 8.0
    VT_bad = VT.copy()
    VT_bad[6] = 0.5
    (inc,) = monitor_series(t, stages, {"lyapunov": V, "VT": VT_bad}, rules)
    assert inc.quantity == "VT" and inc.stage == "B"

    class P:
        gamma, ka, xi, delta = 1.0, 6.0, 3.16, 0.3

    lam = np.linalg.eigvalsh([[1, 1], [1, 6 + 3.16]])[-1]
    floor = 0.5 * lam * 0.3**2  # ≈ 0.42: VT may rise up to there (2.3.9)
    VT_bad[6] = floor - 0.01
    assert monitor_series(t, stages, {"lyapunov": V, "VT": VT_bad}, rules, params=P) == []
    VT_bad[6] = floor + 0.1
    assert len(monitor_series(t, stages, {"lyapunov": V, "VT": VT_bad}, rules, params=P)) == 1


def test_custom_rule_and_unknown_controller():
    hist = [{"t": 0.0, "telemetry": [None]}] + [
        {"t": float(k), "telemetry": [{"stage": "x", "lyapunov": float(k % 3)}]}
        for k in range(1, 7)
    ]
    assert len(monitor_history(hist, 0, "no-such-controller")) == 2  # default rule: always
    rule = MonitorRule("lyapunov", "only in stage y", stages=("y",))
    assert monitor_history(hist, 0, "pfm", rules=[rule]) == []


def test_switching_run_respects_its_lemmas():
    setup = point_mass_setup(
        [(6.0, 1.0)],
        (6.0, 11.0),
        [U],
        controller="switching",
        duration=40.0,
        bounds=((0, 0), (12, 12)),
        delta=3.0,
    )
    sim = Simulation(setup, record=True)
    sim.run()
    stages = [row["telemetry"][0]["stage"] for row in sim.history[1:]]
    assert "B" in stages and stages[-1] == "A"
    params = setup.robots[0].controller_params
    assert monitor_history(sim.history, 0, "switching", params=params) == []
