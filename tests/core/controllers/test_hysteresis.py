"""Hysteresis of Ch. 4's desired-point switch and Ch. 5's track/avoid switch (issue #12)."""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.controllers.polar.controller import AVOIDANCE, TRACKING, PolarParams
from sandbox.core.controllers.polar.controller import init as polar_init
from sandbox.core.controllers.polar.controller import step as polar_step
from sandbox.core.controllers.tracking.controller import TrackingParams, init, step
from sandbox.core.geometry.shapes2d import Circle
from sandbox.core.types import RobotState
from sandbox.core.world import Limits, WorldView


def _view(goal: tuple[float, float], limits: Limits | None = None) -> WorldView:
    return WorldView.of(
        (Circle((10.0, 10.0), 1.0),), t=0.0, dim=2, bounds=(np.zeros(2), np.full(2, 30.0)),
        goal=np.array([goal], float), goal_velocity=np.zeros((1, 2)),
        goal_accel=np.zeros((1, 2)), obstacle_velocity=np.zeros((1, 2)),
        obstacle_accel=np.zeros((1, 2)), radius=1.0, sensor_range=2.0,
        limits=limits or Limits(),
    )  # fmt: skip


def _at(x: float) -> RobotState:
    """A robot on the x axis of the obstacle, at clearance ``10 − x − 2``."""
    return RobotState(np.array([[x, 10.0]]), np.array([[0.0, 0.0]]), np.array([0.0]))


def test_tracking_rides_until_clearance_D_plus_h() -> None:
    params = TrackingParams(hysteresis=0.5)
    view = _view((10.5, 10.0))  # the target inside the region
    memory = init(_at(7.5), view, params)  # clearance 0.5 < D = 1: rides
    _, memory, tel = step(_at(7.5), view, 0.0, params, memory)
    qd = tel.points["desired_goal"][0]
    assert np.linalg.norm(qd - [10.0, 10.0]) - 2.0 >= 1.5  # q'g beyond D + h
    _, memory, tel = step(_at(6.8), view, 0.01, params, memory)  # clearance 1.2: band
    assert tel.stage[0] == 1 and tel.scalars["switches"][0] == 0
    _, memory, tel = step(_at(6.4), view, 0.02, params, memory)  # clearance 1.6 ≥ 1.5
    assert tel.stage[0] == 0 and tel.scalars["switches"][0] == 1
    literal = TrackingParams()
    mem = init(_at(7.5), view, literal)
    _, mem, tel = step(_at(6.8), view, 0.0, literal, mem)  # h = 0: leaves at D
    assert tel.stage[0] == 0


def test_polar_avoids_until_clearance_Do_plus_h() -> None:
    lim = Limits(max_speed=0.2, max_turn_rate=6.0)
    view = _view((25.0, 10.0), lim)  # the obstacle on the line of sight
    for h, stays in ((0.0, False), (0.3, True)):
        params = PolarParams(k=3 * math.pi, ko=3 * math.pi, D=0.1, Do=1.0, hysteresis=h)
        memory = polar_init(_at(7.0), view, params)
        _, memory, tel = polar_step(_at(7.0), view, 0.0, params, memory)  # clearance 1 = Do
        assert tel.stage[0] == AVOIDANCE
        _, memory, tel = polar_step(_at(6.85), view, 0.01, params, memory)  # 1.15
        assert (tel.stage[0] == AVOIDANCE) == stays
        _, memory, tel = polar_step(_at(6.6), view, 0.02, params, memory)  # 1.4 > 1.3
        assert tel.stage[0] == TRACKING
        assert tel.scalars["switches"][0] == 1
