"""Theorem 2.2.1's curvature test: where it applies, and that its verdict is the Hessian's."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.analysis.curvature import curvature_test, tangent_basis
from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary.search import find_stationary_points
from sandbox.core.geometry import Box, Circle, Polygon, Rectangle, Sphere


def points(shapes, goal, **kw):
    f = PotentialField.of(shapes, goal, **kw)
    return f, find_stationary_points(f).points


def test_verdict_agrees_with_eigenvalues_wherever_it_applies():
    shapes = [
        Circle((5.0, 12.0), 2.0),
        Rectangle((15.0, 14.0), (6.0, 2.0), 0.3),
        Circle((22.0, 4.0), 1.0),
        Polygon(
            ((2, 20), (8, 20), (8, 26), (6.5, 26), (6.5, 21.5), (3.5, 21.5), (3.5, 26), (2, 26))
        ),
    ]
    f, pts = points(
        shapes, (12.0, 0.0), k1=1.0, k2=100.0, D=1.5, radius=0.5, bounds=((0, -5), (30, 30))
    )
    applied = 0
    for p in pts:
        c = curvature_test(p, f.goal)
        if c is None:
            continue
        applied += 1
        assert c.verdict == p.kind
        assert c.lambda1 == pytest.approx(p.eigenvalues.max(), rel=1e-6, abs=1e-9)
    assert applied >= 4


def test_3d_deciding_direction_is_the_most_curved():
    # An elongated box's edge: curved across the edge, flat along it.  The saddle
    # verdict must come from the curved direction.
    f, pts = points(
        [Box((0.0, 10.0, 0.0), (2.0, 2.0, 20.0))],
        (0.0, 0.0, 0.0),
        k1=1,
        k2=100,
        D=4,
        bounds=((-20, -20, -20), (20, 30, 20)),
    )
    front = [p for p in pts if abs(p.position[0]) < 1e-6 and abs(p.position[2]) < 1e-6]
    assert len(front) == 1
    c = curvature_test(front[0], f.goal)
    assert c is not None
    assert c.krq == pytest.approx(0.0, abs=1e-12)  # flat face: both directions flat
    assert front[0].kind == "local_minimum" == c.verdict
    s_f, s_pts = points(
        [Sphere((0.0, 10.0, 0.0), 1.0)],
        (0.0, 0.0, 0.0),
        k1=1,
        k2=100,
        D=4,
        bounds=((-20, -20, -20), (20, 30, 20)),
    )
    c = curvature_test(s_pts[0], s_f.goal)
    assert c is not None and c.verdict == "saddle" and c.krq > c.kaq
    assert abs(c.tangent @ c.normal) < 1e-12


def test_overlapping_circles_concave_level_set_not_applicable():
    # Two circles whose repelling regions overlap (Remark 2.2.1 violated), goal on
    # the symmetry axis: behind the gap the level set of Pr1 + Pr2 is concave, so
    # the theorem does not apply there; one of the two points is a local minimum.
    f, pts = points(
        [Circle((-1.6, 10.0), 1.0), Circle((1.6, 10.0), 1.0)],
        (0.0, 0.0),
        k1=1,
        k2=100,
        D=2.0,
        bounds=((-8, -5), (8, 20)),
    )
    axis = [p for p in pts if abs(p.position[0]) < 1e-9]
    assert len(axis) == 2
    for p in axis:
        assert p.active == (0, 1)
        # no coupling, by symmetry
        assert abs(p.hessian_repulsive[0, 1]) < 1e-8 * np.linalg.norm(p.hessian_repulsive)
        assert p.hessian_repulsive[0, 0] > 0  # ∂²Pr/∂x² > 0: Sr concave at q*
        assert curvature_test(p, f.goal) is None
    assert {p.kind for p in axis} == {"local_minimum", "saddle"}
    # Beside the pair only one circle is active: the theorem applies and agrees.
    single = [p for p in pts if len(p.active) == 1]
    assert len(single) == 2
    for p in single:
        c = curvature_test(p, f.goal)
        assert c is not None and c.verdict == p.kind == "saddle"


def test_not_applicable_where_hessians_couple():
    # Same pair, goal off the axis: the stationary points seen by both circles have
    # ∂²Pr/∂x∂y ≠ 0 in the theorem's frame.
    f, pts = points(
        [Circle((-1.6, 10.0), 1.0), Circle((1.6, 10.0), 1.0)],
        (1.5, 0.0),
        k1=1,
        k2=100,
        D=2.0,
        bounds=((-8, -5), (8, 20)),
    )
    multi = [p for p in pts if len(p.active) == 2]
    assert multi
    for p in multi:
        y = (p.position - f.goal) / np.linalg.norm(p.position - f.goal)
        t = np.array([y[1], -y[0]])
        assert abs(t @ p.hessian_repulsive @ y) > 1e-3
        assert curvature_test(p, f.goal) is None


def test_tangent_basis_is_orthonormal():
    for n in (np.array([0.0, 1.0]), np.array([0.3, -0.4, 0.866]), np.array([1.0, 0.0, 0.0])):
        b = tangent_basis(n)
        u = n / np.linalg.norm(n)
        assert b.shape == (n.size, n.size - 1)
        np.testing.assert_allclose(b.T @ b, np.eye(n.size - 1), atol=1e-12)
        np.testing.assert_allclose(b.T @ u, 0.0, atol=1e-12)


def test_none_at_the_goal():
    f, pts = points([Circle((0.0, 5.0), 1.0)], (0.0, 0.0), D=2.0)
    p = pts[0]
    from dataclasses import replace

    assert curvature_test(replace(p, position=f.goal.copy()), f.goal) is None
