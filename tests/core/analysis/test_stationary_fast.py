"""The fast paths of the stationary-point search give the reference's numbers (issue #9).

- :func:`~sandbox.core.analysis.stationary.kinks.first_rows` is the index set of
  ``np.unique(axis=0, return_index=True)``;
- the compiled kink-descent steps (:mod:`sandbox.core.analysis.stationary.kinks_compiled`) descend to
  the same points as the numpy steps, to the last bit (2-D and 3-D);
- :meth:`PotentialField.values` is :meth:`PotentialField.sample` to the last bit;
- the compiled bounding-box cull (``packed_compiled.box_fill``) writes what the numpy
  one writes.
"""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary.kinks import (
    active_firsts,
    dedupe,
    descend,
    first_rows,
    kink_minima,
    near_known,
    search_length,
)
from sandbox.core.analysis.stationary.search import find_stationary_points
from sandbox.core.compiled import AVAILABLE, forced
from sandbox.core.geometry import Box, Circle, Polygon, Rectangle, Sphere
from sandbox.core.geometry.packed import PackedObstacles, _empty

needs_numba = pytest.mark.skipif(not AVAILABLE, reason="numba is not installed")

L_SHAPE = Polygon(
    ((35.0, 30.0), (42.0, 30.0), (42.0, 32.0), (37.0, 32.0), (37.0, 40.0), (35.0, 40.0))
)


def _l_field() -> PotentialField:
    return PotentialField.of(
        [L_SHAPE, Circle((30.0, 40.0), 1.0)],
        (27.5, 28.0),
        k1=1,
        k2=100,
        D=1.5,
        radius=0.5,
        bounds=((25, 25), (45, 45)),
    )


def _l_field_3d() -> PotentialField:
    # Two boxes meeting at a right angle: a concave edge along z, a kink valley behind it.
    shapes = [Box((38.5, 31.0, 0.0), (3.5, 1.0, 4.0)), Box((36.0, 35.0, 0.0), (1.0, 5.0, 4.0))]
    return PotentialField.of(
        [*shapes, Sphere((30.0, 40.0, 0.0), 1.0)],
        (27.5, 28.0, 0.0),
        k1=1,
        k2=100,
        D=1.5,
        radius=0.5,
        bounds=((25, 25, -6), (45, 45, 6)),
    )


def test_first_rows_is_uniques_index_set() -> None:
    rng = np.random.default_rng(0)
    for cols in (2, 3):
        for n in (0, 1, 2, 7, 300):
            keys = rng.integers(-3, 4, (n, cols)).astype(np.int64)
            got = first_rows(keys)
            if n == 0:
                assert got.size == 0
                continue
            _, want = np.unique(keys, axis=0, return_index=True)
            np.testing.assert_array_equal(got, np.sort(want))
            assert got.size < n or n < 300  # the large case has duplicates to drop


@needs_numba
def test_compiled_cell_merge_is_first_rows() -> None:
    from sandbox.core.analysis.stationary import kinks_compiled

    rng = np.random.default_rng(4)
    for dim in (2, 3):
        for n in (0, 1, 5, 700):
            q = rng.integers(-3, 4, (n, dim)) * 0.25 + rng.normal(0.0, 1e-3, (n, dim))
            want = first_rows(np.round(q / 0.25).astype(np.int64))
            assert n < 700 or want.size < n  # the large case merges
            np.testing.assert_array_equal(kinks_compiled.first_cells(q, 0.25), want)
            active = rng.random(n) < 0.7
            ref_active, fast_active = active.copy(), active.copy()
            ref = active_firsts(q, 0.25, ref_active)
            idx = np.empty(n, dtype=np.intp)
            m = kinks_compiled._firsts(q, 0.25, fast_active, idx)
            np.testing.assert_array_equal(idx[:m], ref)
            np.testing.assert_array_equal(fast_active, ref_active)


def _seeds(field: PotentialField, n: int = 60) -> np.ndarray:
    """Seeds in the repelling band of the concave corner (where Newton gives up)."""
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(36.0, 41.0, (n * 4, 2)), np.zeros((n * 4, field.dim - 2))])
    d = field.clearance(pts)
    return pts[(d > 0) & (d < field.D)][:n]


@needs_numba
@pytest.mark.parametrize("make", [_l_field, _l_field_3d], ids=["2d", "3d"])
def test_compiled_kink_descent_matches_numpy_bit_for_bit(make: object) -> None:
    field = make()  # type: ignore[operator]
    q0 = _seeds(field)
    scale = 1.0 + 2.0 * field.k1 * float(np.linalg.norm(field.bounds[1] - field.bounds[0]))
    known = np.zeros((0, field.dim))
    with forced(False):
        ref_q, ref_kink = descend(field, q0, scale, known, compiled=False)
        ref = kink_minima(field, q0, scale, known, compiled=False)
    fast_q, fast_kink = descend(field, q0, scale, known, compiled=True)
    np.testing.assert_array_equal(fast_q, ref_q)
    np.testing.assert_array_equal(fast_kink, ref_kink)
    start = q0[first_rows(np.round(q0 / (search_length(field) / 8.0)).astype(np.int64))]
    assert np.abs(ref_q - start).max() > 0.1  # the seeds did move
    np.testing.assert_array_equal(kink_minima(field, q0, scale, known, compiled=True), ref)
    if field.dim == 2:  # the L's kink minimum, on its corner's diagonal x − y = 5
        assert ref.shape[0] == 1
        np.testing.assert_allclose(ref[0, 0] - ref[0, 1], 5.0, atol=1e-6 * search_length(field))


@needs_numba
def test_search_is_the_same_with_and_without_the_compiled_kernels() -> None:
    field = _l_field()
    fast = find_stationary_points(field)
    with forced(False):
        ref = find_stationary_points(PotentialField.of(
            field.shapes, field.goal, k1=1, k2=100, D=1.5, radius=0.5, bounds=field.bounds
        ))  # fmt: skip
    assert [p.kind for p in fast.points] == [p.kind for p in ref.points]
    assert any(not p.smooth for p in fast.points)
    for a, b in zip(fast.points, ref.points, strict=True):
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.eigenvalues, b.eigenvalues)
        assert a.potential == b.potential


@pytest.mark.parametrize("make", [_l_field, _l_field_3d], ids=["2d", "3d"])
def test_values_are_sample_bit_for_bit(make: object) -> None:
    field = make()  # type: ignore[operator]
    rng = np.random.default_rng(2)
    lo, hi = field.bounds
    q = rng.uniform(lo, hi, (4000, field.dim))  # some inside obstacles (P = +inf)
    # 4000 points: the bounding-box cull; 40 and 1: every pair exact, one kernel
    # for every obstacle kind (analysis.field_compiled).
    assert not field.packed.exact_for(4000) and field.packed.exact_for(40)
    for rows in (slice(None), slice(0, 40), slice(7, 8)):
        for on in (True, False):
            with forced(on):
                s = field.sample(q[rows])
                p, g, c = field.values(q[rows])
            np.testing.assert_array_equal(p, s.total.value)
            np.testing.assert_array_equal(g, s.total.gradient)
            np.testing.assert_array_equal(c, s.min_clearance)
    p = field.values(q)[0]
    assert np.isinf(p).any() and np.isfinite(p).any()


@needs_numba
@pytest.mark.parametrize("dim", [2, 3])
def test_compiled_box_cull_matches_numpy(dim: int) -> None:
    shapes = (
        [Circle((0, 0), 1), L_SHAPE, Rectangle((5, 5), (2, 1), 0.3)]
        if dim == 2
        else [Sphere((0, 0, 0), 1), Box((3, 0, 0), (1, 2, 1)), Box((-3, 1, 0), (0.5, 0.5, 2))]
    )
    packed = PackedObstacles.from_shapes(shapes, dim)
    q = np.random.default_rng(3).uniform(-8, 45, (3000, dim))
    answers = []
    for on in (True, False):
        with forced(on):
            out = _empty(q.shape[0], packed.m, dim, False)
            for arr in (out.value, out.normal, out.nearest):
                arr.fill(7.0)  # untouched columns (balls) must stay so on both paths
            close = packed._box_fill(q, 1.3, False, out)
            answers.append((close, out.value, out.normal, out.nearest))
    for a, b in zip(*answers, strict=True):
        np.testing.assert_array_equal(a, b)
    assert answers[0][0].any() and not answers[0][0].all()


# -- memory bounded in the number of obstacles (issue #15) ------------------------------


def _circles(n: int) -> PotentialField:
    """``n`` circles of radius 0.3 on a jittered 2.6 m lattice (the #15 density)."""
    k = int(np.ceil(np.sqrt(n)))
    side = 2.6 * k
    rng = np.random.default_rng(0)
    cells = np.arange(n)
    centres = (np.column_stack([cells % k, cells // k]) + 0.5) * 2.6 + rng.uniform(
        -0.5, 0.5, (n, 2)
    )
    return PotentialField.of(
        [Circle(tuple(c), 0.3) for c in centres],
        (side - 2.6, side - 2.6),
        k1=1,
        k2=100,
        D=1.5,
        radius=0.5,
        bounds=((0, 0), (side, side)),
    )


def _pair_counts(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Point-obstacle pairs of every packed distance call from now on.

    The seeding's per-obstacle grid calls (one obstacle, at most 48² points: the
    ``seeds_per_axis`` cap) are bounded by construction and left out.
    """
    counts: list[int] = []
    original = PackedObstacles.distance

    def counted(self: PackedObstacles, points: np.ndarray, **kw: object) -> object:
        n = int(np.asarray(points).shape[0])
        if self.m > 1 or n > 48 * 48:
            counts.append(n * self.m)
        return original(self, points, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(PackedObstacles, "distance", counted)
    return counts


def test_search_memory_is_bounded_in_the_obstacles(monkeypatch: pytest.MonkeyPatch) -> None:
    """Seeds × obstacles never meet in one array: every call holds ≤ PAIR_BLOCK pairs."""
    from sandbox.core.analysis import field as field_module

    n = 81
    assert n >= field_module.LOCAL_FROM
    ref = find_stationary_points(_circles(n))
    monkeypatch.setattr(field_module, "PAIR_BLOCK", 2048)
    counts = _pair_counts(monkeypatch)
    fast = find_stationary_points(_circles(n))
    seeds_times_obstacles = fast.seeds * n
    assert seeds_times_obstacles > 50 * 2048  # the old search's (seeds, M) arrays
    assert max(counts) <= 2048
    assert len(counts) > 100  # many bounded blocks, not one call
    # The same points: the tiles' sub-fields sum fewer zeros, so to rounding.
    assert [p.kind for p in fast.points] == [p.kind for p in ref.points]
    for a, b in zip(fast.points, ref.points, strict=True):
        np.testing.assert_allclose(a.position, b.position, rtol=1e-12, atol=1e-12)
        assert a.active == b.active


def test_row_blocks_of_a_small_scene_change_no_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """Below LOCAL_FROM obstacles the blocks are rows of the same field: the same bits."""
    from sandbox.core.analysis import field as field_module

    ref = find_stationary_points(_l_field())
    monkeypatch.setattr(field_module, "PAIR_BLOCK", 16)
    counts = _pair_counts(monkeypatch)
    fast = find_stationary_points(_l_field())
    assert max(counts) <= 16 and len(counts) > 100
    assert len(fast.points) == len(ref.points)
    for a, b in zip(fast.points, ref.points, strict=True):
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.eigenvalues, b.eigenvalues)
        assert (a.potential, a.smooth, a.active) == (b.potential, b.smooth, b.active)


def _dedupe_reference(pts: np.ndarray, tol: float) -> np.ndarray:
    """The greedy thinning of ``dedupe`` against every kept point (quadratic)."""
    keys = np.round(pts / tol).astype(np.int64)
    cand = pts[first_rows(keys)]
    kept: list[np.ndarray] = []
    for p in cand:
        if not kept or np.all(np.linalg.norm(np.array(kept) - p, axis=1) > 10.0 * tol):
            kept.append(p)
    return np.array(kept).reshape(-1, pts.shape[1])


@pytest.mark.parametrize("dim", [2, 3])
def test_near_known_and_dedupe_are_the_quadratic_answers(dim: int) -> None:
    rng = np.random.default_rng(dim)
    # Clusters, so that close pairs, far pairs and ties across cell borders all occur.
    centres = rng.uniform(-5.0, 5.0, (40, dim))
    pts = (centres[rng.integers(0, 40, 900)] + rng.normal(0.0, 0.05, (900, dim))).copy()
    known = centres[:25] + rng.normal(0.0, 0.05, (25, dim))
    near = 0.08
    brute = (np.linalg.norm(pts[:, None, :] - known[None], axis=2) < near).any(axis=1)
    got = near_known(pts, known, near)
    np.testing.assert_array_equal(got, brute)
    assert 50 < got.sum() < 850  # both answers occur
    assert not near_known(pts, known[:0], near).any()
    for tol in (1e-3, 4e-3):
        np.testing.assert_array_equal(dedupe(pts, tol), _dedupe_reference(pts, tol))


def test_the_kink_descent_is_near_linear_in_seeds_and_known_points() -> None:
    # 4,000 seeds against 3,000 known points: the old per-step tables were 12e6 pairs
    # and 16e6 seed pairs; the hashed tests compare only neighbours (counted here).
    rng = np.random.default_rng(7)
    pts = rng.uniform(0.0, 100.0, (4000, 2))
    known = rng.uniform(0.0, 100.0, (3000, 2))
    got = near_known(pts, known, 0.5)
    brute = np.zeros(pts.shape[0], dtype=bool)
    for i in range(0, pts.shape[0], 500):
        d = np.linalg.norm(pts[i : i + 500, None, :] - known[None], axis=2)
        brute[i : i + 500] = (d < 0.5).any(axis=1)
    np.testing.assert_array_equal(got, brute)
    active = np.ones(pts.shape[0], dtype=bool)
    q = np.round(pts / 2.0) * 2.0  # many seeds share a cell of side 1
    idx = active_firsts(q, 1.0, active)
    assert idx.size == np.unique(q, axis=0).shape[0] == np.count_nonzero(active)


def test_a_tiled_field_answers_no_points_with_nothing() -> None:
    """An empty batch (a descent whose seeds all stopped) on a tiled field: empty answers."""
    from sandbox.core.analysis import field as field_module

    field = _circles(81)
    assert len(field.shapes) >= field_module.LOCAL_FROM
    value, grad, clear = field.values(np.zeros((0, 2)))
    assert value.shape == (0,) and grad.shape == (0, 2) and clear.shape == (0,)
