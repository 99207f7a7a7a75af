"""Ch. 5's avoidance heading: the thesis's radial (5.3.16) and boundary following (issue #12)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sandbox.core.controllers.polar.avoid import avoidance_heading, cone_half_angle
from sandbox.core.controllers.polar.controller import AVOIDANCE, PolarParams, init, step
from sandbox.core.geometry.shapes2d import Circle
from sandbox.core.types import RobotState
from sandbox.core.world import Limits, WorldView

PI = math.pi


def _heading(mode: str, offset: float, clear: float = 1.0, side: int = 0, ahead=None):
    """One robot whose outward normal is φoir = 0 and whose target is at ``offset``."""
    one = np.array
    psi, psi_dot, keep, visible = avoidance_heading(
        mode, one([0.0]), one([0.3]), one([clear]), one([0.05]), one([offset]), one([0.7]),
        one([offset if ahead is None else ahead]), 1.0, one([side], dtype=np.int64),
    )  # fmt: skip
    return float(psi[0]), float(psi_dot[0]), int(keep[0]), bool(visible[0])


def test_radial_is_the_thesis_line_of_sight() -> None:
    assert _heading("radial", 3.0) == (0.0, 0.3, 0, False)  # ψ = φoir, ψ̇ = φ̇oir (5.3.16)


def test_cone_is_the_half_plane_at_Do_and_radial_at_contact() -> None:
    beta, slope = cone_half_angle(np.array([0.0, 0.5, 1.0, 1.5, 3.0]), 1.0)
    assert np.allclose(beta, [0.0, PI / 4, PI / 2, 3 * PI / 4, PI])
    assert np.allclose(slope, [0.0, PI / 2, PI / 2, PI / 2, 0.0])


def test_visible_target_is_tracked_hidden_one_gives_the_cone_edge() -> None:
    # visible (|Φ(φrg − φoir)| ≤ β): ψ = φrg, ψ̇ = φ̇rg (5.2.6); σ is not kept
    assert _heading("tangential", 1.2) == (1.2, 0.7, 0, True)
    # hidden on the left: the tangent +π/2 at c = Do, ψ̇ = φ̇oir + β′·ċ (5.2.7)
    psi, psi_dot, keep, visible = _heading("tangential", 2.5)
    assert (psi, keep, visible) == (pytest.approx(PI / 2), 1, False)
    assert psi_dot == pytest.approx(0.3 + (PI / 2) * 0.05)
    # hidden on the right, closer in: the cone edge −β(0.5) = −π/4, pointing outward
    psi, _, keep, _ = _heading("tangential", -2.5, clear=0.5)
    assert (psi, keep) == (pytest.approx(-PI / 4), -1)
    # a tie (target straight behind, Θ = π as in Fig. 5.5) goes to σ = +1
    assert _heading("tangential", PI)[2] == 1


def test_side_is_kept_until_the_target_is_clearly_on_the_other_side() -> None:
    # kept σ = +1 while the predicted target is less than π/4 past straight behind
    assert _heading("tangential", -2.5, side=1, ahead=-(PI - 0.7))[2] == 1
    # beyond π/4 on the other side it reverses
    psi, _, keep, _ = _heading("tangential", -2.5, side=1, ahead=-(PI - 0.9))
    assert keep == -1 and psi == pytest.approx(-PI / 2)
    # the side follows the predicted line of sight, not the present one
    assert _heading("tangential", 2.5, ahead=-2.5)[2] == -1


def _view(goal: tuple[float, float]) -> WorldView:
    return WorldView.of(
        (Circle((10.0, 10.0), 1.0),), t=0.0, dim=2, bounds=(np.zeros(2), np.full(2, 30.0)),
        goal=np.array([goal], float), goal_velocity=np.zeros((1, 2)),
        goal_accel=np.zeros((1, 2)), obstacle_velocity=np.zeros((1, 2)),
        obstacle_accel=np.zeros((1, 2)), radius=1.0, sensor_range=2.0,
        limits=Limits(max_speed=0.2, max_turn_rate=6.0),
    )  # fmt: skip


def test_controller_steers_along_the_boundary_and_keeps_the_side() -> None:
    """Robot at clearance Do left of the obstacle, target behind it: tangential turns
    to ±π/2 (not to π, the radial heading) and keeps its side on the next step."""
    view = _view((25.0, 10.0))
    state = RobotState(np.array([[7.0, 10.0]]), np.array([[0.2, 0.0]]), np.array([0.0]))
    radial = PolarParams(hysteresis=0.3)
    tangential = PolarParams(hysteresis=0.3, avoidance="tangential")
    _, _, tel = step(state, view, 0.0, radial, init(state, view, radial))
    assert tel.stage[0] == AVOIDANCE
    assert abs(tel.scalars["phi_error"][0]) == pytest.approx(PI)  # Φ(θ − φoir), φoir = π
    cmd, memory, tel = step(state, view, 0.0, tangential, init(state, view, tangential))
    assert tel.stage[0] == AVOIDANCE and memory.side[0] == 1  # the tie: σ = +1
    assert tel.scalars["phi_error"][0] == pytest.approx(PI / 2)  # ψ = π + π/2 ≡ −π/2
    assert cmd.value[0, 1] == pytest.approx(-6.0)  # saturated turn towards −π/2
    turned = RobotState(state.position, np.array([[0.0, -0.2]]), np.array([-PI / 2]))
    _, memory, tel = step(turned, view, 0.01, tangential, memory)
    assert memory.side[0] == 1 and tel.scalars["phi_error"][0] == pytest.approx(0.0, abs=1e-9)
