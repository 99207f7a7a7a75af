"""Potentials against closed forms and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.fields.potentials import (
    attractive,
    bump,
    khatib_profile,
    log_barrier_profile,
    repulsive,
    saturated_distance,
    smooth_step_g,
)
from sandbox.core.geometry import Circle, Polygon, Rectangle, stack_distances


def test_attractive_value_gradient_hessian() -> None:
    q = np.array([[3.0, 4.0], [0.0, 0.0]])
    f = attractive(q, np.array([0.0, 0.0]), 2.0, hessian=True)
    assert f.value == pytest.approx([50.0, 0.0])
    assert f.gradient[0] == pytest.approx([12.0, 16.0])
    assert f.hessian is not None
    assert f.hessian[0] == pytest.approx(4.0 * np.eye(2))


def test_log_barrier_closed_form_and_continuity() -> None:
    D, kr = 1.5, 100.0
    d = np.array([0.5, 1.5, 2.0, 0.0, -1.0])
    v, d1, d2 = log_barrier_profile(d, D, kr)
    assert v[0] == pytest.approx(kr * (np.log(3.0) - 1.0 / 1.5))
    assert d1[0] == pytest.approx(kr * (1 / 1.5 - 2.0))
    assert d2[0] == pytest.approx(kr / 0.25)
    assert v[1] == 0.0 and d1[1] == 0.0 and v[2] == 0.0
    assert np.isinf(v[3]) and np.isinf(v[4])
    assert np.all(np.isfinite(d1)) and np.all(np.isfinite(d2))
    # Vanishes continuously at d = D (2.1.5).
    eps = 1e-6
    v_near, d1_near, _ = log_barrier_profile(np.array([D - eps]), D, kr)
    assert abs(v_near[0]) < 1e-8 and abs(d1_near[0]) < 1e-3


@pytest.mark.parametrize("profile", [log_barrier_profile, khatib_profile])
def test_profile_derivatives_match_finite_differences(profile) -> None:
    d = np.linspace(0.2, 1.4, 13)
    h = 1e-6
    _, d1, d2 = profile(d, 1.5, 3.0)
    vp, d1p, _ = profile(d + h, 1.5, 3.0)
    vm, d1m, _ = profile(d - h, 1.5, 3.0)
    np.testing.assert_allclose(d1, (vp - vm) / (2 * h), rtol=1e-5)
    np.testing.assert_allclose(d2, (d1p - d1m) / (2 * h), rtol=1e-5)


def _field(points: np.ndarray, shapes: list, hessian: bool = False):
    dist = stack_distances(shapes, points, hessian=hessian)
    return repulsive(dist, 2.0, 5.0, hessian=hessian)


SHAPES = [
    [Circle((0.0, 0.0), 1.0)],
    [Rectangle((0.0, 0.0), (2.0, 1.0), 0.4)],
    [Polygon(((0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (0, 1)))],
    [Circle((0.0, 0.0), 1.0), Circle((2.5, 0.0), 0.5)],
]


@pytest.mark.parametrize("shapes", SHAPES)
def test_repulsive_gradient_and_hessian_match_finite_differences(shapes: list) -> None:
    rng = np.random.default_rng(1)
    pts = rng.uniform(-3, 5, size=(400, 2))
    f = _field(pts, shapes, hessian=True)
    keep = np.isfinite(f.value) & (f.value > 1e-6)
    pts = pts[keep][:40]
    assert len(pts) >= 10
    f = _field(pts, shapes, hessian=True)
    h = 1e-6
    for axis in range(2):
        e = np.zeros(2)
        e[axis] = h
        fp, fm = _field(pts + e, shapes, hessian=True), _field(pts - e, shapes, hessian=True)
        np.testing.assert_allclose(
            f.gradient[:, axis], (fp.value - fm.value) / (2 * h), rtol=1e-4, atol=1e-5
        )
        assert f.hessian is not None
        np.testing.assert_allclose(
            f.hessian[:, :, axis], (fp.gradient - fm.gradient) / (2 * h), rtol=1e-3, atol=1e-3
        )


def test_bump_and_smooth_step() -> None:
    x = np.array([-1.0, 0.0, 0.5, 1.0, 2.0])
    f = bump(x, 0.0, 1.0)
    assert f[0] == 0 and f[1] == 0 and f[3] == 0 and f[4] == 0
    assert f[2] == pytest.approx(np.exp(-2.0 + -2.0))
    g = smooth_step_g(np.array([-1.0, 0.0, 0.5, 1.0, 3.0]), 0.0, 1.0)
    assert g[0] == pytest.approx(1.0) and g[1] == pytest.approx(1.0)
    assert g[2] == pytest.approx(0.5, abs=1e-9)  # f is symmetric about the midpoint
    assert g[3] == pytest.approx(0.0, abs=1e-12) and g[4] == pytest.approx(0.0, abs=1e-12)
    s = np.linspace(0, 1, 50)
    assert np.all(np.diff(smooth_step_g(s, 0.0, 1.0)) <= 1e-12)


def test_saturated_distance_is_smooth_saturation() -> None:
    rs = 3.0
    d = np.array([0.0, 1.5, 3.0, 10.0])
    dis = saturated_distance(d, rs)
    assert dis == pytest.approx([0.0, 1.5, 3.0, 3.0], abs=1e-9)
