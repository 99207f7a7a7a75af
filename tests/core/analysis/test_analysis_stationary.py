"""Stationary points of the composite potential (Ch. 2, Definition 4, Theorem 2.2.1).

Reference values: the thesis's Examples 1 and 2, and an independent computation
for other fields: the 1-D problem on the goal→obstacle axis solved by bisection,
the Hessian by central finite differences of a closed-form ``P`` written here
(not the package's geometry or potentials).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sandbox.core.analysis.curvature import curvature_test
from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary.search import classify, find_stationary_points, seed_points
from sandbox.core.geometry import Box, Circle, Polygon, Rectangle, Sphere

K1, K2, DI = 1.0, 100.0, 10.0


def sig3(x: float) -> str:
    return f"{x:.3g}"


def example_field(shape: object, dim: int) -> PotentialField:
    lo, hi = [-30.0] * dim, [30.0] * dim
    hi[1] = 40.0
    goal = [0.0] * dim
    return PotentialField.of([shape], goal, k1=K1, k2=K2, D=DI, radius=0.0, bounds=(lo, hi))


def the_point(points, position, tol=1e-4):
    hits = [p for p in points if np.linalg.norm(p.position - np.asarray(position)) < tol]
    assert len(hits) == 1, (
        f"no unique stationary point at {position}: {[p.position for p in points]}"
    )
    return hits[0]


# -- the thesis's examples ----------------------------------------------------------


@pytest.mark.parametrize(
    ("shape", "dim"),
    [(Circle((0.0, 18.0), 3.0), 2), (Sphere((0.0, 18.0, 0.0), 3.0), 3)],
    ids=["circle", "sphere"],
)
def test_example_1_saddle(shape, dim):
    f = example_field(shape, dim)
    res = find_stationary_points(f)
    q_star = [0.0, 22.7986] + [0.0] * (dim - 2)
    p = the_point(res.points, q_star)
    assert [sig3(x) for x in p.position[1:2]] == ["22.8"]
    assert abs(p.position[1] - 22.7986) < 5e-5
    assert p.kind == "saddle"
    # H = diag(7.5025, −32.9123): 3 significant figures (the thesis rounds q* first).
    assert [sig3(x) for x in p.eigenvalues] == ["7.5"] * (dim - 1) + ["-32.9"]
    np.testing.assert_allclose(p.eigenvalues[[0, -1]], [7.5025, -32.9123], rtol=2e-4)
    c = curvature_test(p, f.goal)
    assert c is not None and c.verdict == "saddle"
    assert (sig3(c.kaq), sig3(c.krq)) == ("0.0439", "0.208")
    assert c.kaq == pytest.approx(0.0439, rel=2e-3)
    assert c.krq == pytest.approx(0.2084, rel=2e-3)
    assert res.local_minima == ()


@pytest.mark.parametrize(
    ("shape", "dim"),
    [(Rectangle((0.0, 18.0), (8.0, 6.0)), 2), (Box((0.0, 18.0, 0.0), (8.0, 6.0, 4.0)), 3)],
    ids=["rectangle", "box"],
)
def test_example_2_local_minimum(shape, dim):
    f = example_field(shape, dim)
    res = find_stationary_points(f)
    q_star = [0.0, 22.7986] + [0.0] * (dim - 2)
    p = the_point(res.points, q_star)
    assert p.kind == "local_minimum"
    assert [sig3(x) for x in p.eigenvalues] == ["-2"] * (dim - 1) + ["-32.9"]
    np.testing.assert_allclose(p.eigenvalues[[0, -1]], [-2.0, -32.9123], rtol=2e-4)
    c = curvature_test(p, f.goal)
    assert c is not None and c.verdict == "local_minimum"
    assert sig3(c.kaq) == "0.0439"
    assert c.krq == pytest.approx(0.0, abs=1e-12)
    assert p.potential == pytest.approx(res.local_minima[0].potential)
    # The flat face's corners add saddles beside the minimum, none of them minima.
    assert len(res.local_minima) == 1
    assert all(q.kind == "saddle" for q in res.points if q is not p)


# -- independent reference: 1-D axis problem + finite differences -----------------


def bisect(f, a, b, tol=1e-13):
    fa = f(a)
    for _ in range(200):
        m = 0.5 * (a + b)
        fm = f(m)
        if (fm > 0) == (fa > 0):
            a, fa = m, fm
        else:
            b = m
        if b - a < tol:
            break
    return 0.5 * (a + b)


def barrier(d, k2, D):
    if d <= 0:
        return math.inf
    if d >= D:
        return 0.0
    return k2 * (math.log(D / d) - (D - d) / D)


def axis_root(goal_dist_of_face, R, k1, k2, D):
    """y (distance from the goal along the axis) with 2k1·y = k2(1/d − 1/D), d = y − L − R."""
    L = goal_dist_of_face
    return bisect(lambda y: 2 * k1 * y - k2 * (1 / (y - L - R) - 1 / D), L + R + 1e-12, L + R + D)


def fd_hessian(P, q, h=1e-4):
    q = np.asarray(q, float)
    n = q.size
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            ei, ej = np.eye(n)[i] * h, np.eye(n)[j] * h
            H[i, j] = (P(q + ei + ej) - P(q + ei - ej) - P(q - ei + ej) + P(q - ei - ej)) / (
                4 * h * h
            )
    return H


def box_dist(q_local, half):
    a = np.abs(q_local) - half
    out = np.linalg.norm(np.maximum(a, 0.0))
    return out if out > 0 else float(a.max())


CASES = []


def _case_circle():
    # Off-origin goal, robot radius 0.5, obstacle off-axis: the axis is goal→centre.
    goal = np.array([3.0, -2.0])
    c = np.array([9.0, 6.0])
    r, R, k1, k2, D = 2.0, 0.5, 1.0, 100.0, 1.5
    u = (c - goal) / np.linalg.norm(c - goal)
    L = np.linalg.norm(c - goal) + r  # distance from goal to the far side of the circle
    y = axis_root(L, R, k1, k2, D)
    q = goal + y * u

    def P(p):
        d = np.linalg.norm(p - c) - r - R
        return k1 * float((p - goal) @ (p - goal)) + barrier(d, k2, D)

    field = PotentialField.of([Circle(tuple(c), r)], goal, k1=k1, k2=k2, D=D, radius=R)
    return field, q, P, "saddle"


def _case_sphere():
    goal = np.array([1.0, 2.0, -1.0])
    c = np.array([6.0, 9.0, 3.0])
    r, R, k1, k2, D = 1.5, 0.3, 0.5, 40.0, 2.0
    u = (c - goal) / np.linalg.norm(c - goal)
    y = axis_root(np.linalg.norm(c - goal) + r, R, k1, k2, D)
    q = goal + y * u

    def P(p):
        d = np.linalg.norm(p - c) - r - R
        return k1 * float((p - goal) @ (p - goal)) + barrier(d, k2, D)

    field = PotentialField.of([Sphere(tuple(c), r)], goal, k1=k1, k2=k2, D=D, radius=R)
    return field, q, P, "saddle"


def _case_rotated_rectangle():
    # A rectangle turned by 0.6 rad whose local +y face faces away from the goal.
    goal = np.array([2.0, 1.0])
    theta, w, h = 0.6, 10.0, 3.0
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    u = rot @ np.array([0.0, 1.0])
    c = goal + 8.0 * u
    R, k1, k2, D = 0.5, 1.0, 100.0, 1.5
    y = axis_root(8.0 + h / 2, R, k1, k2, D)
    q = goal + y * u

    def P(p):
        d = box_dist(rot.T @ (p - c), np.array([w / 2, h / 2])) - R
        return k1 * float((p - goal) @ (p - goal)) + barrier(d, k2, D)

    field = PotentialField.of(
        [Rectangle(tuple(c), (w, h), theta)], goal, k1=k1, k2=k2, D=D, radius=R
    )
    return field, q, P, "local_minimum"


def _case_box():
    goal = np.array([0.0, 0.0, 0.0])
    c = np.array([0.0, 12.0, 0.0])
    size = np.array([6.0, 4.0, 5.0])
    R, k1, k2, D = 0.5, 1.0, 100.0, 3.0
    y = axis_root(12.0 + size[1] / 2, R, k1, k2, D)
    q = goal + y * np.array([0.0, 1.0, 0.0])

    def P(p):
        d = box_dist(p - c, size / 2) - R
        return k1 * float((p - goal) @ (p - goal)) + barrier(d, k2, D)

    field = PotentialField.of([Box(tuple(c), tuple(size))], goal, k1=k1, k2=k2, D=D, radius=R)
    return field, q, P, "local_minimum"


@pytest.mark.parametrize(
    "make",
    [_case_circle, _case_sphere, _case_rotated_rectangle, _case_box],
    ids=["circle-R0.5", "sphere-R0.3", "rotated-rectangle", "box-R0.5"],
)
def test_against_independent_reference(make):
    field, q_ref, P, kind = make()
    res = find_stationary_points(field)
    p = the_point(res.points, q_ref, tol=1e-6)
    np.testing.assert_allclose(p.position, q_ref, atol=1e-8)
    H = fd_hessian(P, q_ref)
    ref_eig = np.sort(np.linalg.eigvalsh(-H))[::-1]
    np.testing.assert_allclose(p.eigenvalues, ref_eig, rtol=1e-4, atol=1e-4)
    assert p.kind == kind == classify(ref_eig)
    assert p.potential == pytest.approx(P(q_ref), rel=1e-12)
    c = curvature_test(p, field.goal)
    assert c is not None and c.verdict == kind
    # (2.2.9): λ1 = (∂Pa/∂y)(krq − kaq) is the largest tangential eigenvalue.
    assert c.lambda1 == pytest.approx(p.eigenvalues[0], rel=1e-6)


# -- behaviour ---------------------------------------------------------------------


def test_goal_excluded_and_empty_fields():
    f = PotentialField.of([], (1.0, 2.0), bounds=((0, 0), (5, 5)))
    res = find_stationary_points(f)
    assert res.points == () and res.goal_is_minimum
    far = PotentialField.of([Circle((20.0, 20.0), 1.0)], (0.0, 0.0), D=1.5)
    res = find_stationary_points(far)
    assert all(np.linalg.norm(p.position - far.goal) > 1.0 for p in res.points)
    assert len(res.points) == 1 and res.points[0].kind == "saddle"


def test_classify_signs():
    assert classify(np.array([-1.0, -2.0])) == "local_minimum"
    assert classify(np.array([1.0, -2.0])) == "saddle"
    assert classify(np.array([3.0, 1.0])) == "local_maximum"


def test_seeds_only_in_repelling_regions():
    f = PotentialField.of([Circle((10.0, 10.0), 2.0)], (0.0, 0.0), D=1.5, radius=0.5)
    seeds = seed_points(f)[1:]  # the first is the goal
    d = f.clearance(seeds)
    assert seeds.shape[0] > 10
    assert np.all((d > 0) & (d < f.D))


def ten_obstacle_field(D=1.5):
    rng = np.random.default_rng(1)
    shapes = [
        Circle((float(x), float(y)), float(r))
        for (x, y), r in zip(rng.uniform(5, 40, (5, 2)), rng.uniform(1, 3, 5), strict=True)
    ]
    shapes += [
        Rectangle((float(x), float(y)), (4.0, 2.0), float(a))
        for (x, y), a in zip(rng.uniform(5, 40, (4, 2)), rng.uniform(0, 3, 4), strict=True)
    ]
    shapes.append(
        Polygon(((20, 10), (30, 10), (30, 18), (28, 18), (28, 12), (22, 12), (22, 18), (20, 18)))
    )
    return PotentialField.of(
        shapes, (27.5, 28.0), k1=1, k2=100, D=D, radius=0.5, bounds=((0, 0), (45, 45))
    )


def test_ten_obstacles_match_a_dense_search():
    """The seeded search finds what a dense grid of seeds finds (its speed: ``bench``)."""
    f = ten_obstacle_field()
    res = find_stationary_points(f)
    # Reference: plain grid seeds at D/8 everywhere in the repelling regions.
    lo, hi = f.bounds
    h = f.D / 8
    axes = [np.arange(lo[k] + h / 2, hi[k], h) for k in range(2)]
    grid = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)
    d = f.clearance(grid)
    ref = find_stationary_points(f, seeds=grid[(d > 0) & (d < f.D)])
    key = sorted((p.kind, *np.round(p.position, 5)) for p in res.points)
    ref_key = sorted((p.kind, *np.round(p.position, 5)) for p in ref.points)
    assert key == ref_key
    assert len(res.local_minima) >= 3  # rectangles and the U give minima
    for p in res.points:
        assert p.residual < 1e-6


def test_field_is_the_one_the_controllers_use():
    from sandbox.core.controllers.common import standard_field
    from sandbox.core.world import Limits, Obstacle, Target, World

    f = ten_obstacle_field()
    world = World(
        dim=2,
        bounds=f.bounds,
        obstacles=tuple(Obstacle(f"o{i}", s) for i, s in enumerate(f.shapes)),
        targets={"g": Target("g", f.goal)},
    )
    q = np.random.default_rng(0).uniform(0, 45, (2000, 2))
    view = world.view(0.0, ("g",) * len(q), radius=f.radius, sensor_range=2.0, limits=Limits())
    _, _, p = standard_field(q, view.goal, view, f.k1, f.k2, f.D)
    s = f.sample(q)
    ok = np.isfinite(p.value)
    np.testing.assert_array_equal(ok, np.isfinite(s.total.value))
    np.testing.assert_allclose(s.total.value[ok], p.value[ok], rtol=1e-12)
    np.testing.assert_allclose(s.total.gradient[ok], p.gradient[ok], rtol=1e-9, atol=1e-9)


L_SHAPE = Polygon(
    ((35.0, 30.0), (42.0, 30.0), (42.0, 32.0), (37.0, 32.0), (37.0, 40.0), (35.0, 40.0))
)


def test_kink_minimum_behind_a_sharp_concave_corner():
    # The goal faces the outside of the L; in the inner corner the clearance is a
    # minimum over the two arms: P has a kink on the diagonal with a minimum on it.
    f = PotentialField.of(
        [L_SHAPE], (27.5, 28.0), k1=1, k2=100, D=1.5, radius=0.5, bounds=((25, 25), (45, 45))
    )
    res = find_stationary_points(f)
    kinks = [p for p in res.points if not p.smooth]
    assert len(kinks) == 1
    k = kinks[0]
    assert k.kind == "local_minimum" and k.residual > 1.0  # ∇P does not vanish there
    # Independent: brute-force minimum of P along the corner's diagonal.
    t = np.linspace(0.5, 2.5, 200001)
    diag = np.c_[37.0 + t, 32.0 + t]
    P = f.potential(diag)
    np.testing.assert_allclose(k.position, diag[np.argmin(P)], atol=2e-5)
    assert k.potential == pytest.approx(P.min(), rel=1e-8)
    # Without the kink search it is missed; it is the lowest minimum, so Pc needs it.
    smooth_only = find_stationary_points(f, nonsmooth=False)
    assert all(p.smooth for p in smooth_only.points)
    assert [p.kind for p in smooth_only.points].count("local_minimum") == 0
    from sandbox.core.analysis.attraction import centripetal_threshold

    assert centripetal_threshold(res.points) == pytest.approx(k.potential)
    assert curvature_test(k, f.goal) is None or not k.smooth
    # Rounded corners (Definition 14, rf ≥ D + R): the geometry draws the arc with
    # chords, so a tiny kink remains, with a far smaller jump of ∇P.
    rounded = PotentialField.of(
        [Polygon(L_SHAPE.vertices, rf=2.0)],
        (27.5, 28.0),
        k1=1,
        k2=100,
        D=1.5,
        radius=0.5,
        bounds=((25, 25), (45, 45)),
    )
    r2 = find_stationary_points(rounded)
    (m2,) = r2.local_minima
    assert m2.residual < 0.1 * k.residual
    assert np.linalg.norm(m2.position - k.position) > 0.1


# -- large repelling ranges -----------------------------------------------------------


def grid_minima(f: PotentialField, n: int = 401) -> tuple[np.ndarray, float]:
    """Brute force: interior nodes of an ``n × n`` grid where ``P`` is below its 8 neighbours."""
    axes, pts = f.grid(n)
    p = f.potential(pts).reshape(n, n)
    centre = p[1:-1, 1:-1]
    is_min = np.isfinite(centre)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if (di, dj) != (0, 0):
                is_min &= centre < p[1 + di : n - 1 + di, 1 + dj : n - 1 + dj]
    i, j = np.nonzero(is_min)
    cell = float(max(axes[0][1] - axes[0][0], axes[1][1] - axes[1][0]))
    return np.column_stack([axes[0][i + 1], axes[1][j + 1]]), cell


# Two small rectangles whose D = 20 repelling regions overlap leave a local minimum
# in the gap between them; with seeds at D/4 = 5 m (the old spacing, larger than
# the obstacles) the search missed it.
GAP_SHAPES = [
    Rectangle((22.15, 14.66), (3.03, 3.44), 2.67),
    Circle((11.81, 23.70), 2.55),
    Rectangle((28.61, 12.18), (0.94, 3.02), 0.45),
]


def test_large_D_minima_match_a_brute_force_grid():
    f = PotentialField.of(
        GAP_SHAPES, (18.0, 31.85), k1=1, k2=100, D=20, radius=0.5, bounds=((0, 0), (40, 40))
    )
    res = find_stationary_points(f)
    found = np.array([p.position for p in res.local_minima]).reshape(-1, 2)
    ref, cell = grid_minima(f)
    assert len(ref) >= 2  # the gap's minimum and the one near the goal (pushed off it)
    # Every grid minimum is a found one, and every found one a grid minimum.
    for q in ref:
        assert np.min(np.linalg.norm(found - q, axis=1)) < 2 * cell, (q, found)
    for q in found:
        assert np.min(np.linalg.norm(ref - q, axis=1)) < 2 * cell, (q, ref)
    for p in res.local_minima:
        assert p.residual < 1e-6
        # The grid minimum next to it is no lower: it is that minimum, refined.
        near = ref[np.linalg.norm(ref - p.position, axis=1) < 2 * cell]
        assert p.potential <= f.potential(near).min() + 1e-9
    # The old spacing (D/4) misses the gap's minimum: the test has teeth.
    old = find_stationary_points(f, spacing=f.D / 4.0)
    assert len(old.local_minima) < len(res.local_minima)


def test_seed_spacing_is_capped_by_the_extents():
    def field(D):
        return PotentialField.of(
            [Circle((10.0, 8.5), 2.5)], (18.0, 13.5), D=D, radius=0.5, bounds=((0, 0), (20, 16))
        )

    small, big = seed_points(field(1.5)), seed_points(field(1000.0))
    assert big.shape[0] >= 20  # was 1 (the goal alone) with spacing D/4 = 250 m
    assert seed_points(field(20.0)).shape[0] >= 20  # was 19
    assert small.shape[0] > 10
    # The saddle behind the circle is found whatever D: P there matches a fine grid.
    for D in (20.0, 1000.0):
        f = field(D)
        res = find_stationary_points(f)
        (s,) = res.of_kind("saddle")
        assert s.residual < 1e-6
        assert res.local_minima == ()  # the goal is repelled: P's minimum is past the bounds
        ref, _ = grid_minima(f, 201)
        assert len(ref) == 0
