"""Level curves as drawn: the same levels, within their tolerance of contourpy's
exact lines, segment counts bounded (no browser)."""

from __future__ import annotations

import contourpy
import numpy as np
import pytest
import shapely

from sandbox.core.analysis.field import PotentialField
from sandbox.core.geometry import Sphere
from sandbox.report.field_bench import random_polygons
from sandbox.report.field_grid import (
    DRAWN_STEEP,
    POTENTIALS,
    FieldGrid,
    choose_levels,
    compute_field,
    level_curves,
    level_sets,
)

#: The browser's simplification: a share of a grid cell (sandbox.ui.fieldview).
SIMPLIFY = 0.35
SHAPES = tuple(random_polygons(10))
FIELDS = {
    "bench": PotentialField.of(
        SHAPES, (27.5, 28.0), k1=1.0, k2=100.0, D=1.5, radius=0.5, bounds=((0, 0), (45, 45))
    ),
    "goal_in_corner": PotentialField.of(
        SHAPES, (44.0, 1.0), k1=2.0, k2=100.0, D=1.5, radius=0.5, bounds=((0, 0), (45, 30))
    ),
    "goal_outside": PotentialField.of(
        SHAPES, (50.0, -3.0), k1=0.5, k2=100.0, D=1.5, radius=0.5, bounds=((0, 0), (45, 45))
    ),
}


def grids() -> list[tuple[str, FieldGrid]]:
    out = [(f"{name}@{res}", compute_field(f, resolution=res)) for name, f in FIELDS.items()
           for res in (120, 200)]  # fmt: skip
    sphere = PotentialField.of(
        (Sphere((5.0, 5.0, 5.0), 1.0),), (8.0, 8.0, 5.0), radius=0.5,
        bounds=(np.zeros(3), np.full(3, 10.0)),
    )  # fmt: skip
    out.append(("3d-slice@120", compute_field(sphere, resolution=120, z=6.5)))
    return out


GRIDS = grids()


def cell(grid: FieldGrid) -> float:
    return float(grid.x[1] - grid.x[0])


def traced(grid: FieldGrid, potential: str, levels: np.ndarray, steep: float) -> list[np.ndarray]:
    """contourpy's exact lines per level, as contourpy.contour_generator makes them
    (masked by NaN), as segments ``(S, 2, 2)``."""
    z = grid.values(potential)  # type: ignore[arg-type]
    mask = grid.mask(potential, steep)  # type: ignore[arg-type]
    if mask is not None:
        z = np.where(mask, np.nan, z)
    gen = contourpy.contour_generator(grid.x, grid.y, z, name="serial", line_type="Separate")
    out = []
    for level in levels:
        lines = [ln for ln in gen.lines(float(level)) if len(ln) >= 2]  # type: ignore[union-attr]
        segs = [np.stack([ln[:-1], ln[1:]], axis=1) for ln in lines]
        out.append(np.concatenate(segs) if segs else np.zeros((0, 2, 2)))
    return out


def deviation(points: np.ndarray, segs: np.ndarray) -> float:
    """The largest distance from ``points`` to the polylines ``segs``."""
    if len(points) == 0:
        return 0.0
    geom = shapely.multilinestrings(segs)
    return float(shapely.distance(shapely.points(points.reshape(-1, 2)), geom).max())


@pytest.mark.parametrize(("name", "grid"), GRIDS, ids=[n for n, _ in GRIDS])
def test_exact_curves_match_contourpy(name: str, grid: FieldGrid) -> None:
    """Unsimplified curves: per level the segment count of contourpy's lines, every
    vertex within 5 % of a cell of them (the attractive circles are drawn exactly,
    contourpy's vertices interpolate Pa linearly along the cell edges)."""
    for potential in POTENTIALS:
        curves = level_curves(grid, potential)
        want = traced(grid, potential, curves.levels, 0.2)
        got = [curves.segments[curves.level_index == k] for k in range(curves.levels.size)]
        counts = [(len(g), len(w)) for g, w in zip(got, want, strict=True)]
        assert all(g == w for g, w in counts), (potential, counts)
        for g, w in zip(got, want, strict=True):
            assert deviation(g, w) <= 0.05 * cell(grid), potential
            assert deviation(w, g) <= 0.05 * cell(grid), potential


@pytest.mark.parametrize(("name", "grid"), GRIDS, ids=[n for n, _ in GRIDS])
def test_simplified_sets_stay_within_tolerance_of_contourpy(name: str, grid: FieldGrid) -> None:
    """The browser's level sets (tolerance 0.35 cell): the same levels; every vertex
    of contourpy's exact lines within the tolerance of the drawn segments and every
    drawn vertex within it of contourpy's lines; far fewer segments than the exact
    lines (≤ 25 %), the attractive circles no more than Douglas–Peucker would keep."""
    tol = SIMPLIFY * cell(grid)
    for potential in POTENTIALS:
        levels, drawn = level_sets(grid, potential, tolerance=tol)
        np.testing.assert_array_equal(levels, choose_levels(grid, potential))
        exact = traced(grid, potential, levels, DRAWN_STEEP)
        assert [len(d) == 0 for d in drawn] == [len(e) == 0 for e in exact], potential
        for d, e in zip(drawn, exact, strict=True):
            assert deviation(e, d) <= tol * (1 + 1e-9), potential
            assert deviation(d, e) <= tol * (1 + 1e-9), potential
        n_drawn, n_exact = sum(map(len, drawn)), sum(map(len, exact))
        assert n_drawn <= 0.25 * n_exact, (potential, n_drawn, n_exact)
        if potential == "attractive":
            lines = [shapely.line_merge(shapely.multilinestrings(e)) for e in exact if len(e)]
            dp = shapely.simplify(lines, tol, preserve_topology=False)
            kept = sum(len(shapely.get_coordinates(p)) - shapely.get_num_geometries(p) for p in dp)
            assert n_drawn <= kept, (n_drawn, kept)
            assert n_drawn >= 0.5 * kept, (n_drawn, kept)


def test_level_sets_without_tolerance_are_level_curves() -> None:
    grid = GRIDS[0][1]
    for potential in ("attractive", "repulsive"):  # the composite's stop elsewhere
        curves = level_curves(grid, potential)
        _, sets = level_sets(grid, potential, tolerance=0.0)
        assert [len(s) for s in sets] == np.bincount(
            curves.level_index, minlength=curves.levels.size
        ).tolist()
        np.testing.assert_array_equal(np.concatenate(sets), curves.segments)


def test_generator_traces_what_contour_generator_traces() -> None:
    """FieldGrid.generator (shared nodes, boolean mask) gives contourpy.contour_generator's
    lines (1-D axes, NaN mask) point for point."""
    grid = compute_field(FIELDS["bench"], resolution=150)
    for potential, steep in (("repulsive", 0.2), ("composite", 0.2), ("composite", DRAWN_STEEP)):
        levels = choose_levels(grid, potential)
        z = np.where(grid.mask(potential, steep), np.nan, grid.values(potential))
        ref = contourpy.contour_generator(
            grid.x, grid.y, z, name="serial", line_type="ChunkCombinedOffset", corner_mask=True
        )
        for a, b in zip(
            grid.generator(potential, steep).multi_lines(levels),
            ref.multi_lines(levels),
            strict=True,
        ):
            for x, y in zip(a, b, strict=True):  # type: ignore[arg-type]
                np.testing.assert_array_equal(x[0], y[0])


def test_composite_levels_are_the_free_space_quantiles() -> None:
    grid = compute_field(FIELDS["bench"], resolution=200)
    free = grid.composite[~grid.mask("composite")]
    qs = np.unique(np.quantile(free, np.linspace(0.0, 0.9, 17)[1:]))
    np.testing.assert_array_equal(choose_levels(grid, "composite"), qs[qs > free.min()])
