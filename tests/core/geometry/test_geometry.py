"""Tests for sandbox.core.geometry: signed distances, normals, Hessians, cutoff."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sandbox.core.compiled import forced
from sandbox.core.geometry import (
    Box,
    Circle,
    Distance,
    Polygon,
    Rectangle,
    Shape,
    Sphere,
    stack_distances,
)

L_SMALL = ((0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2))  # inner corner at (1, 1)
L_BIG = ((0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4))  # inner corner at (2, 2)
SQ2 = math.sqrt(2.0)
# Chords approximate a rounded corner's arc: 16 per quarter turn, sagitta rf(1 - cos(π/64)).
ARC_TOL = 1.0 - math.cos(math.pi / 64) + 1e-9

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def pts(*rows: tuple[float, ...]) -> np.ndarray:
    return np.array(rows, dtype=float)


def close(a: object, b: object, tol: float = 1e-12) -> None:
    np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0.0, atol=tol)


def proj(n: object) -> np.ndarray:
    """I - n nᵀ."""
    v = np.asarray(n, dtype=float)
    return np.eye(len(v)) - np.outer(v, v)


# --------------------------------------------------------------------------- hand-computed


def test_circle_outside_inside_and_centre() -> None:
    c = Circle((1, 1), 2)
    d = c.distance(pts((4, 5), (1.5, 1), (1, 1)), hessian=True)
    close(d.value, [3.0, -1.5, -2.0])
    close(d.normal, [[0.6, 0.8], [1.0, 0.0], [1.0, 0.0]])
    close(d.nearest, [[2.2, 2.6], [3.0, 1.0], [3.0, 1.0]])
    assert d.hessian is not None
    close(d.hessian[0], proj([0.6, 0.8]) / 5.0)
    close(d.hessian[1], proj([1.0, 0.0]) / 0.5)
    assert np.all(np.isfinite(d.hessian))


def test_rectangle_rotated_by_quarter_pi() -> None:
    a = math.pi / 4
    r = Rectangle((0, 0), (2, 4), a)  # half sizes 1 (local x), 2 (local y)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    local = pts((3, 0), (0.5, 0), (2, 3), (0, -2.5))
    d = r.distance(local @ rot.T, hessian=True)
    close(d.value, [2.0, -0.5, SQ2, 0.5])
    ex, ey = rot[:, 0], rot[:, 1]
    close(d.normal, [ex, ex, [0.0, 1.0], -ey])  # corner (1, 2): local (1,1)/√2 -> (0, 1)
    close(d.nearest, pts((1, 0), (1, 0), (1, 2), (0, -2)) @ rot.T)
    assert d.hessian is not None
    close(d.hessian[[0, 1, 3]], np.zeros((3, 2, 2)))
    close(d.hessian[2], proj([0.0, 1.0]) / SQ2)
    lo, hi = r.bounds()
    close(lo, [-3 / SQ2, -3 / SQ2])
    close(hi, [3 / SQ2, 3 / SQ2])


@pytest.mark.parametrize("verts", [L_SMALL, L_SMALL[::-1]], ids=["ccw", "cw"])
def test_concave_l_polygon(verts: tuple[tuple[float, float], ...]) -> None:
    p = Polygon(verts)
    d = p.distance(pts((1.6, 1.3), (0.8, 0.9), (3, 2), (0.6, 1.5)), hessian=True)
    r = math.sqrt(0.05)
    close(d.value, [0.3, -r, SQ2, -0.4])
    n_corner = np.array([0.2, 0.1]) / r  # from the point towards the inner corner (1, 1)
    close(d.normal, [[0, 1], n_corner, [1 / SQ2, 1 / SQ2], [1, 0]])
    close(d.nearest, [[1.6, 1.0], [1.0, 1.0], [2.0, 1.0], [1.0, 1.5]], tol=1e-9)
    assert d.hessian is not None
    close(d.hessian[0], np.zeros((2, 2)))
    close(d.hessian[1], -proj(n_corner) / r)  # inside near a concave corner: ρ = d < 0
    close(d.hessian[2], proj([1 / SQ2, 1 / SQ2]) / SQ2)
    # reference is the area centroid: three unit squares' centres averaged
    close(p.reference, [(0.5 + 1.5 + 0.5) / 3, (0.5 + 0.5 + 1.5) / 3])


def test_rounded_concave_corner_and_exact_convex_corners() -> None:
    p = Polygon(L_BIG, rf=1.0)
    # The arc of radius 1 at the inner corner (2, 2) is centred at (3, 3).
    d = p.distance(pts((2.5, 2.5), (2, 2)))
    close(d.value, [1 - math.sqrt(0.5), -(SQ2 - 1)], tol=ARC_TOL)
    assert d.value[0] > 0 > d.value[1]  # the old corner is now inside the obstacle
    # Straight edges and convex corners are untouched (exactly, to 1e-9).
    far = pts((5, -1), (-1, 5), (5, 3), (-1, -1), (3.5, 1.5), (5, 1))
    close(p.distance(far).value, [SQ2, SQ2, SQ2, SQ2, -0.5, 1.0], tol=1e-9)
    close(Polygon(L_BIG).distance(far).value, p.distance(far).value, tol=1e-9)
    # Without rounding the inner corner is sharp.
    close(Polygon(L_BIG).distance(pts((2.5, 2.5))).value, [0.5])


def test_rounding_that_encloses_a_hole() -> None:
    # A C shape whose 0.5-wide mouth is closed by rf = 0.5: the cavity becomes a hole.
    outer = [(0, 0), (10, 0), (10, 10), (5.25, 10), (5.25, 8), (8, 8), (8, 2), (2, 2)]
    outer += [(2, 8), (4.75, 8), (4.75, 10), (0, 10)]
    p = Polygon(tuple(outer), rf=0.5)
    assert len(shapely.get_parts(p.to_shapely())[0].interiors) == 1
    d = p.distance(pts((5, 4), (5, 9.5), (1, 1)))
    close(d.value[[0, 2]], [2.0, -1.0], tol=1e-9)  # in the hole (outside); in a wall
    close(d.normal[0], [0.0, 1.0], tol=1e-9)  # away from the obstacle, into the hole
    assert -0.5 < d.value[1] < 0.0  # the mouth is filled (its top sags between arcs)
    ref = shapely.distance(p.to_shapely().boundary, shapely.Point(5, 9.5))
    close(d.value[1], -ref, tol=1e-9)


def test_sphere() -> None:
    s = Sphere((1, 2, 3), 1)
    d = s.distance(pts((1, 2, 6), (1.5, 2, 3), (1, 2, 3)), hessian=True)
    close(d.value, [2.0, -0.5, -1.0])
    close(d.normal, [[0, 0, 1], [1, 0, 0], [1, 0, 0]])
    close(d.nearest, [[1, 2, 4], [2, 2, 3], [2, 2, 3]])
    assert d.hessian is not None
    close(d.hessian[0], proj([0, 0, 1]) / 3.0)
    close(d.hessian[1], proj([1, 0, 0]) / 0.5)
    close(d.hessian[2], np.zeros((3, 3)))


def test_box_face_edge_corner_inside() -> None:
    b = Box((0, 0, 0), (2, 4, 6))  # half sizes 1, 2, 3
    q = pts((3, 0, 0), (2, 3, 0), (2, 3, 4), (0.5, 0, 0), (0, 0, -2.5))
    d = b.distance(q, hessian=True)
    s3 = math.sqrt(3.0)
    close(d.value, [2.0, SQ2, s3, -0.5, -0.5])
    n_edge = np.array([1, 1, 0]) / SQ2
    n_corner = np.ones(3) / s3
    close(d.normal, [[1, 0, 0], n_edge, n_corner, [1, 0, 0], [0, 0, -1]])
    close(d.nearest, [[1, 0, 0], [1, 2, 0], [1, 2, 3], [1, 0, 0], [0, 0, -3]])
    assert d.hessian is not None
    e = np.array([0.0, 0.0, 1.0])
    close(d.hessian[0], np.zeros((3, 3)))
    close(d.hessian[1], (proj(n_edge) - np.outer(e, e)) / SQ2)
    close(d.hessian[2], proj(n_corner) / s3)
    close(d.hessian[3:], np.zeros((2, 3, 3)))
    with pytest.raises(NotImplementedError):
        b.to_shapely()


def test_no_nan_at_degenerate_points() -> None:
    cases: list[tuple[Shape, np.ndarray]] = [
        (Circle((0, 0), 1), pts((0, 0), (1, 0))),
        (Polygon(L_SMALL), pts((1, 1), (0, 0), (1.5, 1), (1.5, 1.5), (0.5, 0.5))),
        (Polygon(L_BIG, rf=1.0), pts((3, 3), (4, 2))),
        (Rectangle((0, 0), (2, 2), 0.3), pts((0, 0))),
        (Sphere((0, 0, 0), 1), pts((0, 0, 0), (0, 0, 1))),
        (Box((0, 0, 0), (2, 2, 2)), pts((0, 0, 0), (1, 1, 1), (1, 0, 0))),
    ]
    for shape, q in cases:
        d = shape.distance(q, hessian=True)
        for arr in (d.value, d.normal, d.nearest, d.hessian):
            assert arr is not None and np.all(np.isfinite(arr)), shape
        close(np.linalg.norm(d.normal, axis=1), np.ones(len(q)))


# --------------------------------------------------------------------------- strategies

coord = st.floats(-5, 5, allow_nan=False)
seeds = st.integers(0, 2**32 - 2)


@st.composite
def circles(draw: st.DrawFn) -> Circle:
    return Circle((draw(coord), draw(coord)), draw(st.floats(0.1, 3)))


@st.composite
def rectangles(draw: st.DrawFn) -> Rectangle:
    size = (draw(st.floats(0.1, 5)), draw(st.floats(0.1, 5)))
    return Rectangle((draw(coord), draw(coord)), size, draw(st.floats(-math.pi, math.pi)))


@st.composite
def polygons(draw: st.DrawFn) -> Polygon:
    """Star-shaped polygons (possibly concave), either orientation, maybe rounded."""
    n = draw(st.integers(3, 10))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    angles = np.cumsum(gaps) / gaps.sum() * 2 * math.pi + draw(st.floats(0, math.pi))
    radii = np.array(draw(st.lists(st.floats(0.3, 3.0), min_size=n, max_size=n)))
    c = np.array([draw(coord), draw(coord)])
    verts = c + radii[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    if draw(st.booleans()):
        verts = verts[::-1]
    assume(shapely.Polygon(verts).is_valid)
    return Polygon(tuple(map(tuple, verts)), rf=draw(st.sampled_from([0.0, 0.0, 0.2, 0.7])))


@st.composite
def spheres(draw: st.DrawFn) -> Sphere:
    return Sphere((draw(coord), draw(coord), draw(coord)), draw(st.floats(0.1, 3)))


@st.composite
def boxes(draw: st.DrawFn) -> Box:
    size = (draw(st.floats(0.1, 5)), draw(st.floats(0.1, 5)), draw(st.floats(0.1, 5)))
    return Box((draw(coord), draw(coord), draw(coord)), size)


shapes_2d = st.one_of(circles(), rectangles(), polygons())
shapes_any = st.one_of(circles(), rectangles(), polygons(), spheres(), boxes())


def sample(shape: Shape, seed: int, n: int = 300, margin: float = 2.0) -> np.ndarray:
    lo, hi = shape.bounds()
    return np.random.default_rng(seed).uniform(lo - margin, hi + margin, (n, shape.dim))


# --------------------------------------------------------------------------- properties


@SETTINGS
@given(shape=st.one_of(rectangles(), polygons()), seed=seeds)
def test_polygonal_shapes_match_shapely(shape: Shape, seed: int) -> None:
    q = sample(shape, seed)
    geom = shape.to_shapely()
    d = shape.distance(q)
    ref = shapely.distance(geom.boundary, shapely.points(q))
    inside = shapely.contains_xy(geom, q[:, 0], q[:, 1])
    clear = ref > 1e-7
    np.testing.assert_array_equal((d.value < 0)[clear], inside[clear])
    close(np.abs(d.value), ref, tol=1e-9)
    close(np.linalg.norm(q - d.nearest, axis=1), np.abs(d.value), tol=1e-9)
    close(shapely.distance(geom.boundary, shapely.points(d.nearest)), 0.0, tol=1e-9)
    close(np.linalg.norm(d.normal, axis=1), 1.0)


@SETTINGS
@given(shape=circles(), seed=seeds)
def test_circle_matches_shapely(shape: Circle, seed: int) -> None:
    q = sample(shape, seed)
    d = shape.distance(q)
    exact = shapely.distance(shapely.Point(shape.center), shapely.points(q)) - shape.radius
    close(d.value, exact, tol=1e-9)
    # to_shapely is a 256-gon: containment agrees away from its chords (sagitta ≤ 3e-4 r).
    clear = np.abs(exact) > 1e-3
    inside = shapely.contains_xy(shape.to_shapely(), q[:, 0], q[:, 1])
    np.testing.assert_array_equal((d.value < 0)[clear], inside[clear])


def _derivative_errors(shape: Shape, q: np.ndarray, h: float = 1e-6) -> tuple[float, float, float]:
    """Max errors of normal vs FD gradient and Hessian vs FD of normal at generic points.

    Generic: |d| > 1e-2, and neither the normal nor the Hessian jumps within ``h``
    (that would mean a medial axis or a vertex/edge region boundary is straddled).
    """
    d0 = shape.distance(q, hessian=True)
    assert d0.hessian is not None
    grad = np.zeros_like(q)
    hess = np.zeros_like(d0.hessian)
    ok = np.abs(d0.value) > 1e-2
    for i in range(shape.dim):
        step = np.zeros(shape.dim)
        step[i] = h
        dp = shape.distance(q + step, hessian=True)
        dm = shape.distance(q - step, hessian=True)
        assert dp.hessian is not None and dm.hessian is not None
        grad[:, i] = (dp.value - dm.value) / (2 * h)
        hess[:, :, i] = (dp.normal - dm.normal) / (2 * h)
        ok &= np.abs(dp.normal - d0.normal).max(axis=1) < 1e-3
        ok &= np.abs(dm.normal - d0.normal).max(axis=1) < 1e-3
        ok &= np.abs(dp.hessian - dm.hessian).max(axis=(1, 2)) < 1e-3
    g_err = float(np.abs(grad - d0.normal).max(axis=1)[ok].max(initial=0.0))
    h_err = float(np.abs(hess - d0.hessian).max(axis=(1, 2))[ok].max(initial=0.0))
    return g_err, h_err, float(ok.mean())


@SETTINGS
@given(shape=shapes_any, seed=seeds)
def test_normals_and_hessians_match_finite_differences(shape: Shape, seed: int) -> None:
    g_err, h_err, generic = _derivative_errors(shape, sample(shape, seed, n=200))
    assert generic > 0.8
    assert g_err < 1e-6
    assert h_err < 1e-3  # FD of the normal: O(h²/ρ³) with ρ ≥ 1e-2, plus rounding


@SETTINGS
@given(shape=shapes_any, seed=seeds, offset=st.lists(coord, min_size=3, max_size=3))
def test_translated(shape: Shape, seed: int, offset: list[float]) -> None:
    o = np.array(offset[: shape.dim])
    moved = shape.translated(o)
    q = sample(shape, seed, n=100)
    a = shape.distance(q, hessian=True)
    b = moved.distance(q + o, hessian=True)
    close(b.value, a.value, tol=1e-9)
    close(b.normal, a.normal, tol=1e-9)
    close(b.nearest, a.nearest + o, tol=1e-9)
    assert a.hessian is not None and b.hessian is not None
    close(b.hessian, a.hessian, tol=1e-6)
    close(moved.reference, shape.reference + o, tol=1e-9)
    close(moved.bounds()[0], shape.bounds()[0] + o, tol=1e-9)
    close(moved.bounds()[1], shape.bounds()[1] + o, tol=1e-9)
    assert moved.dim == shape.dim


@SETTINGS
@given(shape=shapes_any, seed=seeds, cutoff=st.floats(0.0, 3.0))
def test_cutoff_is_exact_near_and_a_lower_bound_far(shape: Shape, seed: int, cutoff: float) -> None:
    q = np.vstack([sample(shape, seed, 150, margin=0.1), sample(shape, seed + 1, 150, margin=6)])
    exact = shape.distance(q, hessian=True)
    cut = shape.distance(q, hessian=True, cutoff=cutoff)
    lo, hi = shape.bounds()
    box = np.linalg.norm(q - np.clip(q, lo, hi), axis=1)
    near = box <= cutoff
    assert near.any() and (~near).any()
    assert exact.hessian is not None and cut.hessian is not None
    for a, b in [
        (cut.value, exact.value),
        (cut.normal, exact.normal),
        (cut.nearest, exact.nearest),
        (cut.hessian, exact.hessian),
    ]:
        np.testing.assert_array_equal(a[near], b[near])
    assert np.all(exact.value[exact.value <= cutoff] == cut.value[exact.value <= cutoff])
    assert np.all(cut.value[~near] > cutoff)
    assert np.all(cut.value[~near] <= exact.value[~near] + 1e-12)
    for arr in (cut.value, cut.normal, cut.nearest):
        assert np.all(np.isfinite(arr))
    # Far points are either answered exactly (balls always are) or by the box.
    boxed = ~near & (cut.value != exact.value)
    close(cut.hessian[boxed], 0.0)


@SETTINGS
@given(shapes=st.lists(shapes_2d, min_size=1, max_size=4), seed=seeds)
def test_stack_distances_matches_each_shape(shapes: list[Shape], seed: int) -> None:
    """The packed set (compiled and numpy paths) answers as each shape does.

    Exact everywhere without a cutoff; with one, the answers agree wherever either
    is within the cutoff, and beyond it both are lower bounds above the cutoff.
    """
    q = np.random.default_rng(seed).uniform(-8, 8, (150, 2))
    for compiled in (True, False):
        with forced(compiled):
            for cutoff in (None, 1.0):
                s = stack_distances(shapes, q, hessian=True, cutoff=cutoff)
                m = len(shapes)
                assert s.value.shape == (150, m)
                assert s.normal.shape == s.nearest.shape == (150, m, 2)
                assert s.hessian is not None and s.hessian.shape == (150, m, 2, 2)
                for j, shape in enumerate(shapes):
                    d = shape.distance(q, hessian=True)
                    assert d.hessian is not None
                    rows = slice(None)
                    if cutoff is not None:
                        rows = (d.value <= cutoff) | (s.value[:, j] <= cutoff)
                        assert np.all(s.value[~rows, j] > cutoff)
                        assert np.all(s.value[~rows, j] <= d.value[~rows] + 1e-12)
                    np.testing.assert_array_equal(s.value[rows, j], d.value[rows])
                    np.testing.assert_array_equal(s.normal[rows, j], d.normal[rows])
                    np.testing.assert_array_equal(s.nearest[rows, j], d.nearest[rows])
                    np.testing.assert_array_equal(s.hessian[rows, j], d.hessian[rows])
            assert stack_distances(shapes, q).hessian is None


def test_stack_distances_edge_cases() -> None:
    q = np.zeros((5, 3))
    s = stack_distances([], q, hessian=True, cutoff=1.0)
    assert s.value.shape == (5, 0)
    assert s.normal.shape == s.nearest.shape == (5, 0, 3)
    assert s.hessian is not None and s.hessian.shape == (5, 0, 3, 3)
    assert stack_distances([], q).hessian is None
    mixed = stack_distances([Sphere((0, 0, 0), 1), Box((3, 0, 0), (1, 1, 1))], q)
    close(mixed.value, np.tile([-1.0, 2.5], (5, 1)))
    with pytest.raises(ValueError):
        stack_distances([Circle((0, 0), 1)], q)
    empty = stack_distances([Circle((0, 0), 1), Polygon(L_SMALL)], np.zeros((0, 2)), cutoff=1)
    assert empty.value.shape == (0, 2)
    assert isinstance(Circle((0, 0), 1).distance(np.zeros((0, 2))), Distance)


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "make",
    [
        lambda: Polygon(((0, 0), (1, 1), (1, 0), (0, 1))),  # bow-tie
        lambda: Polygon(((0, 0), (1, 0), (2, 0))),  # zero area
        lambda: Polygon(((0, 0), (1, 0))),
        lambda: Polygon(((0, 0, 0), (1, 0, 0), (0, 1, 0))),  # type: ignore[arg-type]
        lambda: Polygon(((0, 0), (1, 0), (0, math.nan))),
        lambda: Polygon(L_SMALL, rf=-1.0),
        lambda: Circle((0, 0), -1.0),
        lambda: Circle((0, 0), 0.0),
        lambda: Circle((0, 0, 0), 1.0),  # type: ignore[arg-type]
        lambda: Circle((math.inf, 0), 1.0),
        lambda: Circle((0, 0), "big"),  # type: ignore[arg-type]
        lambda: Rectangle((0, 0), (1, -1)),
        lambda: Rectangle((0, 0), (1, 1, 1)),  # type: ignore[arg-type]
        lambda: Rectangle((0, 0), (1, 1), math.nan),
        lambda: Sphere((0, 0), 1.0),  # type: ignore[arg-type]
        lambda: Sphere((0, 0, 0), math.nan),
        lambda: Box((0, 0, 0), (1, 1)),  # type: ignore[arg-type]
        lambda: Box((0, 0, 0), (1, 0, 1)),
    ],
)
def test_invalid_inputs_raise(make: object) -> None:
    with pytest.raises(ValueError):
        make()  # type: ignore[operator]


def test_invalid_queries_raise() -> None:
    c = Circle((0, 0), 1)
    with pytest.raises(ValueError):
        c.distance(np.zeros((4, 3)))
    with pytest.raises(ValueError):
        c.distance(np.zeros(2))
    with pytest.raises(ValueError):
        c.distance(np.zeros((4, 2)), cutoff=-1.0)
    with pytest.raises(ValueError):
        c.translated(np.zeros(3))


def test_shapes_are_frozen_values() -> None:
    p = Polygon(L_SMALL, rf=0.2)
    assert p == Polygon([list(v) for v in L_SMALL], rf=0.2)  # type: ignore[arg-type]
    assert hash(p) == hash(Polygon(L_SMALL, rf=0.2))
    with pytest.raises(AttributeError):
        p.rf = 1.0  # type: ignore[misc]
    assert Circle((0, 0), 1).dim == 2 and Box((0, 0, 0), (1, 1, 1)).dim == 3
