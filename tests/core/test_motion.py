"""Prescribed motions of obstacles and targets."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.motion import ConstantVelocity, Samples, Sine, Static, Waypoints


def test_static_and_constant_velocity() -> None:
    p0 = np.array([1.0, 2.0])
    assert Static().at(5.0, p0).position == pytest.approx(p0)
    k = ConstantVelocity((0.5, -1.0)).at(2.0, p0)
    assert k.position == pytest.approx([2.0, 0.0])
    assert k.velocity == pytest.approx([0.5, -1.0])


def test_waypoints_loop_and_stop() -> None:
    p0 = np.array([3.0, 3.0])
    m = Waypoints(((3.0, 3.0), (9.0, 3.0)), speed=1.0, loop=True)
    assert m.at(2.0, p0).position == pytest.approx([5.0, 3.0])
    assert m.at(8.0, p0).position == pytest.approx([7.0, 3.0])  # on the way back
    assert m.at(8.0, p0).velocity == pytest.approx([-1.0, 0.0])
    assert m.at(12.0, p0).position == pytest.approx([3.0, 3.0])
    once = Waypoints(((9.0, 3.0),), speed=1.0, loop=False)
    assert once.at(100.0, p0).position == pytest.approx([9.0, 3.0])
    assert once.at(100.0, p0).velocity == pytest.approx([0.0, 0.0])


def test_sine_is_eq_5_4_1() -> None:
    """x' = 0.09t; xg = (√2/2)x' + (√2/2)sin(0.15x'), yg = (√2/2)x' − (√2/2)sin(0.15x')."""
    m = Sine(direction=(1.0, 1.0), speed=0.09, amplitude=1.0, wavenumber=0.15)
    p0 = np.zeros(2)
    for t in (0.0, 10.0, 123.4):
        xp = 0.09 * t
        r = np.sqrt(2) / 2
        expect = [r * xp + r * np.sin(0.15 * xp), r * xp - r * np.sin(0.15 * xp)]
        assert m.at(t, p0).position == pytest.approx(expect)
    h = 1e-5
    k = m.at(50.0, p0)
    fd = (m.at(50.0 + h, p0).position - m.at(50.0 - h, p0).position) / (2 * h)
    assert k.velocity == pytest.approx(fd, rel=1e-6)
    fda = (m.at(50.0 + h, p0).velocity - m.at(50.0 - h, p0).velocity) / (2 * h)
    assert k.acceleration == pytest.approx(fda, rel=1e-4, abs=1e-9)
    assert np.linalg.norm(k.velocity) < 0.1  # vg < 0.1 m/s (§5.4)


def test_samples_interpolate_linearly() -> None:
    m = Samples(times=(0.0, 1.0, 3.0), points=((0.0, 0.0), (1.0, 0.0), (1.0, 2.0)))
    p0 = np.zeros(2)
    assert m.at(0.5, p0).position == pytest.approx([0.5, 0.0])
    assert m.at(2.0, p0).position == pytest.approx([1.0, 1.0])
    assert m.at(2.0, p0).velocity == pytest.approx([0.0, 1.0])
    assert m.at(9.0, p0).position == pytest.approx([1.0, 2.0])
