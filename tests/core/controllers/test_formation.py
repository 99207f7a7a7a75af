"""The Ch. 6 formation controller's pieces: Lemma 4's one swing, consensus over S(t),
the leader frame and the detour direction (6.3.4)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.controllers.formation.controller import leader_frame
from sandbox.core.controllers.formation.graph import (
    consensus_step,
    edges_at,
    link_matrix,
    never_connected,
)
from sandbox.core.controllers.formation.params import FormationParams, FormationTeam
from sandbox.core.robots.models import DoubleIntegratorParams
from sandbox.sim.engine import Simulation
from tests.engine_util import point_mass_setup

KA = 0.04
E0 = np.array([30.0, -20.0])  # initial position error (m), below e_max: Pa quadratic
V0 = np.array([-6.0, 9.0])  # initial velocity error (m/s): both components swing back


def _swings(x: np.ndarray, floor: float) -> int:
    """Changes of monotonicity of ``x`` while ``|x| > floor`` (rounding ignored)."""
    keep = np.abs(x[:-1]) > floor
    dx = np.diff(x)[keep]
    s = np.sign(dx[np.abs(dx) > 1e-12])
    return int(np.count_nonzero(s[1:] != s[:-1]))


def _error(zeta: float) -> np.ndarray:
    """``qr − qg`` ``(steps, 2)`` of one agent tracking a static leader in open space."""
    setup = point_mass_setup(
        [(500.0, 500.0)], (500.0, 500.0), [], controller="formation",
        duration=150.0, bounds=((0, 0), (1000, 1000)), ka=KA, zeta=zeta,
    )  # fmt: skip
    robot = replace(
        setup.robots[0],
        x0=np.array([*(500.0 + E0), *V0]),
        model_params=DoubleIntegratorParams(max_speed=None),
    )
    setup = replace(
        setup, robots=(robot,), config=replace(setup.config, dt=0.1, goal_tolerance=1e-9)
    )
    sim = Simulation(setup)
    sim.run()
    return np.array([h["position"][0] for h in sim.history]) - 500.0  # type: ignore[index]


def test_lemma_4_critical_damping_swings_at_most_once() -> None:
    e = _error(1.0)
    assert FormationParams(ka=KA).xi == pytest.approx(2 * np.sqrt(KA))
    for c in range(2):
        assert _swings(e[:, c], 1e-6 * np.abs(e[:, c]).max()) <= 1
    assert np.abs(e[-1]).max() < 1e-6 * np.abs(E0).max()  # converged (Lemma 1)


def test_lemma_4_light_damping_oscillates() -> None:
    e = _error(0.2)  # ξ = 0.4·√ka, well below 2√ka
    for c in range(2):
        assert _swings(e[:, c], 1e-6 * np.abs(e[:, c]).max()) >= 3


def _team(schedule: dict[str, object], kc: object = ((1.0, 0.0), (0.0, 1.0))) -> FormationTeam:
    return FormationTeam.model_validate(
        {
            "leader": "L",
            "offsets": {"a": (0.0, 0.0), "b": (100.0, 0.0), "c": (0.0, 100.0)},
            "schedule": schedule,
            "Kc": kc,
            "lam": 1.0,
        },
        strict=False,
    )


def _run(team: FormationTeam, x0: np.ndarray, t_end: float, dt: float = 0.1) -> np.ndarray:
    x = x0.copy()
    kc = np.asarray(team.Kc)
    for k in range(round(t_end / dt)):
        x = consensus_step(x, link_matrix(team, edges_at(team, k * dt)), kc, team.lam, dt)
    return x


X0 = np.array([[0.0, 0.0], [30.0, -10.0], [-20.0, 25.0], [5.0, 40.0]])  # row 0: X0 = c0·1


def test_consensus_under_switching_sequentially_complete_graphs() -> None:
    # No graph alone joins everyone to X0; their union does (sequentially complete).
    team = _team(
        {"kind": "random", "dwell": 2.0, "seed": 3,
         "graphs": [[("a", "L"), ("b", "c")], [("a", "b")], [("a", "c")]]}
    )  # fmt: skip
    assert never_connected(team) == ()
    x = _run(team, X0, 400.0)
    assert np.abs(x[1:] - x[0]).max() < 1e-3  # every Xµ → X0 = c0·1 (Corollary 1)


def test_no_consensus_is_forced_when_an_agent_is_never_connected() -> None:
    team = _team({"kind": "fixed", "edges": [("a", "L"), ("a", "b")]})
    assert never_connected(team) == ("c",)
    x = _run(team, X0, 200.0)
    assert np.abs(x[1:3] - x[0]).max() < 1e-3  # a and b reach X0
    np.testing.assert_allclose(x[3], X0[3])  # c hears nobody: it stays where it was
    assert np.linalg.norm(x[3] - x[1]) > 40.0


def test_an_irreducible_kc_gives_one_common_value_without_the_hand_off() -> None:
    # Theorem 1: with Kc irreducible the outputs agree on c0·1 (both components equal).
    team = _team({"kind": "fixed", "edges": [("a", "b"), ("b", "c")]}, kc=((0.5, 0.5), (0.5, 0.5)))
    x = _run(team, X0, 200.0)
    assert np.ptp(x[1:], axis=0).max() < 1e-6
    assert x[1, 0] == pytest.approx(x[1, 1], abs=1e-6)


def test_the_leader_frame_is_right_and_forward() -> None:
    right, fwd, omega = leader_frame(np.array([0.0, 10.0]), np.zeros(2), np.array([1.0, 0.0]))
    np.testing.assert_allclose(fwd, [0, 1])
    np.testing.assert_allclose(right, [1, 0])  # thesis: x right, y forward
    assert omega == 0.0
    # Turning left at 0.1 rad/s: a = ω × v.
    _, _, omega = leader_frame(np.array([0.0, 10.0]), np.array([-1.0, 0.0]), np.zeros(2))
    assert omega == pytest.approx(0.1)


def test_registered_and_peer_aware() -> None:
    spec = CONTROLLERS["formation"]
    assert spec.needs_peers and spec.output == "accel" and spec.dims == frozenset({2})
