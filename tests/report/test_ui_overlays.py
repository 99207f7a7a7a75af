"""Field sampling and level curves of the overlays (no browser)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sandbox.core.analysis.field import PotentialField
from sandbox.core.controllers import get_controller
from sandbox.core.fields.potentials import attractive, repulsive
from sandbox.core.geometry import Circle, Polygon, Rectangle, Sphere, stack_distances
from sandbox.report.field_bench import bench_field
from sandbox.report.field_grid import STEEP, choose_levels, compute_field, level_curves
from sandbox.sim.batch import field_for_robot
from sandbox.ui.meshes import extrude, obstacle_mesh, region_outline
from tests.engine_util import point_mass_setup

BOUNDS = (np.zeros(2), np.array([20.0, 16.0]))
SHAPES = (
    Circle((10.0, 8.5), 2.5),
    Rectangle((4.0, 12.0), (3.0, 1.0), 0.3),
    Polygon(((13, 2), (17, 2), (17, 6), (16, 6), (16, 3), (13, 3))),
)
PARAMS = PotentialField.of(SHAPES, (18.0, 13.5), k1=1.0, k2=100.0, D=1.5, radius=0.5, bounds=BOUNDS)


def field_on(shapes, bounds=BOUNDS, field=PARAMS):
    """``field`` with other obstacles or bounds."""
    return replace(field, shapes=tuple(shapes), bounds=tuple(np.asarray(b, float) for b in bounds))


def reference(shapes, params, pts):
    """Pa and Pr straight from sandbox.core.fields.potentials (no windows, no cutoff)."""
    pa = attractive(pts, np.asarray(params.goal), params.k1).value
    dist = stack_distances(shapes, pts)
    dist = type(dist)(dist.value - params.radius, dist.normal, dist.nearest)
    pr = repulsive(dist, params.D, params.k2).value
    return pa, pr


def test_field_matches_core_potentials():
    grid = compute_field(PARAMS, resolution=120)
    gx, gy = np.meshgrid(grid.x, grid.y)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    pa, pr = reference(SHAPES, PARAMS, pts)
    np.testing.assert_allclose(grid.pa.ravel(), pa, rtol=1e-12)
    finite = np.isfinite(pr)
    np.testing.assert_allclose(grid.pr.ravel()[finite], pr[finite], rtol=1e-9, atol=1e-9)
    assert np.all(np.isinf(grid.pr.ravel()[~finite]))
    assert np.array_equal(grid.blocked.ravel(), ~finite)


def test_grid_covers_bounds_with_square_cells():
    grid = compute_field(PARAMS, resolution=101)
    assert grid.x[0] == 0 and grid.x[-1] == 20 and grid.y[0] == 0 and grid.y[-1] == 16
    assert len(grid.x) == 101
    assert abs((grid.x[1] - grid.x[0]) - (grid.y[1] - grid.y[0])) < 1e-2


def test_no_obstacles_gives_zero_repulsion():
    grid = compute_field(field_on(()), resolution=50)
    assert not grid.pr.any() and not grid.blocked.any()
    assert choose_levels(grid, "repulsive").size > 0  # levels exist, curves do not
    assert level_curves(grid, "repulsive").count == 0
    assert level_curves(grid, "composite").count > 0


def test_repulsive_levels_are_evenly_spaced_clearances():
    grid = compute_field(PARAMS, resolution=200)
    levels = choose_levels(grid, "repulsive")
    assert np.all(np.diff(levels) > 0) and np.all(np.isfinite(levels))
    # Each level is Pr at a clearance inside the band, so a ring around the circle.
    curves = level_curves(grid, "repulsive", levels)
    assert curves.count > 0
    mid = curves.segments.mean(axis=1)
    near_circle = np.linalg.norm(mid - np.array([10.0, 8.5]), axis=1) < 2.5 + 0.5 + 1.5 + 0.3
    ring = curves.level_index[near_circle]
    radii = [
        np.median(np.linalg.norm(mid[near_circle][ring == k] - [10.0, 8.5], axis=1))
        for k in np.unique(ring)
    ]
    gaps = np.diff(sorted(radii))
    assert gaps.min() > 0.05  # no smear: rings are clearly apart


def test_composite_levels_avoid_the_steep_shell():
    grid = compute_field(PARAMS, resolution=200)
    levels = choose_levels(grid, "composite")
    free = grid.composite[~grid.mask("composite")]
    assert levels.max() <= np.quantile(free, 0.9) + 1e-9
    curves = level_curves(grid, "composite", levels)
    mid = curves.segments.mean(axis=1)
    d = stack_distances(SHAPES, mid).value.min(axis=1) - PARAMS.radius
    cell = grid.x[1] - grid.x[0]
    assert d.min() > STEEP * PARAMS.D - 2 * cell


def test_attractive_curves_are_circles_about_goal():
    grid = compute_field(PARAMS, resolution=150)
    curves = level_curves(grid, "attractive")
    r = np.linalg.norm(curves.segments[:, 0] - np.array(PARAMS.goal), axis=1)
    expected = np.sqrt(curves.levels[curves.level_index] / PARAMS.k1)
    np.testing.assert_allclose(r, expected, rtol=0.02, atol=0.05)


def test_moving_an_obstacle_changes_the_curves():
    a = level_curves(compute_field(PARAMS), "composite")
    moved = (SHAPES[0].translated(np.array([2.0, 1.0])), *SHAPES[1:])
    b = level_curves(compute_field(field_on(moved)), "composite")
    assert a.count != b.count or not np.allclose(a.segments, b.segments)


def test_three_d_slice_skips_far_shapes():
    bounds = (np.zeros(3), np.full(3, 10.0))
    sphere = Sphere((5.0, 5.0, 5.0), 1.0)
    params = PotentialField.of((sphere,), (8.0, 8.0, 5.0), radius=0.5, bounds=bounds)
    near = compute_field(params, resolution=60, z=5.0)
    far = compute_field(params, resolution=60, z=9.5)
    assert near.blocked.any() and near.pr.max() > 0
    assert not far.pr.any()
    assert near.pa.min() == pytest.approx(0.0, abs=0.1)  # goal in the slice
    assert far.pa.min() == pytest.approx(4.5**2, rel=0.05)


def test_the_overlay_draws_the_field_the_spec_declares():
    """The UI samples field_for_robot's field (the spec's ``field(params)``, as analyze)."""
    pfm = get_controller("pfm").params(k1=2.0, k2=50.0, D=3.0)
    tracking = get_controller("tracking").params(ka=4.0, kr=1.0, D=1.0)
    setup = point_mass_setup([(1.0, 1.0)], (9.0, 9.0), [Circle((5.0, 5.0), 1.0)])
    for params, want in ((pfm, (2.0, 50.0, 3.0)), (tracking, (2.0, 1.0, 1.0))):  # ka/2 (4.3.5)
        robot = replace(setup.robots[0], controller_params=params)
        field, _ = field_for_robot(setup, robot)
        grid = compute_field(field, resolution=40)
        assert (grid.field.k1, grid.field.k2, grid.field.D) == want
        k = np.argmin(np.abs(grid.x - 1.0)), np.argmin(np.abs(grid.y - 1.0))
        q = np.array([grid.x[k[0]], grid.y[k[1]]])
        assert grid.pa[k[1], k[0]] == pytest.approx(want[0] * np.sum((q - 9.0) ** 2))


def test_field_and_curves_cover_the_grid():
    """200×200 grid, 10 polygons (its speed is a ``bench`` figure, never a test)."""
    result = bench_field(repeats=1)
    assert result["grid"] == 40000
    assert result["segments"] > 1000


def test_extruded_mesh_is_closed_and_local():
    poly = Polygon(((0, 0), (4, 0), (4, 4), (2, 2), (0, 4)))
    verts, faces = obstacle_mesh(poly, 0.5)
    assert faces.max() < len(verts)
    assert verts[:, 2].min() == 0 and verts[:, 2].max() == 0.5
    # Local frame: centred on the reference point.
    assert np.allclose((verts[:, :2].min(0) + verts[:, :2].max(0)) / 2, [2, 2] - poly.reference)
    # Closed surface: the divergence theorem gives the prism's volume.
    tri = verts[faces]
    volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6
    assert volume == pytest.approx(poly.to_shapely().area * 0.5, rel=1e-9)
    _, f2 = extrude(Circle((1, 1), 1).to_shapely(), 1.0)
    assert len(f2) > 0


def test_region_outline_is_buffer_of_clearance():
    outline = region_outline(Circle((3, 3), 1.0), 2.0)
    r = np.linalg.norm(outline[:, :, :2].reshape(-1, 2), axis=1)
    np.testing.assert_allclose(r, 3.0, rtol=5e-3)
    assert region_outline(Sphere((0, 0, 0), 1.0), 1.0).shape[1:] == (2, 3)
