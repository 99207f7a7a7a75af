"""Potential fields on a grid and their level curves (contourpy), for the overlays.

The field a robot sees is the :class:`~sandbox.core.analysis.field.PotentialField`
its controller's spec declares (``ControllerSpec.field``, the one ``analyze`` and
the basin maps use, :func:`sandbox.sim.batch.field_for_robot`): ``Pa = k1‖q − qg‖²``
(2.1.3) and the log barrier ``Pr`` (2.1.5) of gain ``k2`` summed over obstacles,
with the robot's radius subtracted from every distance.  It is sampled on a regular grid over the scene bounds (a horizontal
slice in 3-D).  Repulsion vanishes beyond ``D``, so each obstacle is evaluated only
on the grid window of its bounding box grown by ``D + R`` (index slicing of the
regular grid, then one vectorised distance call with ``cutoff = D``): the cost is
proportional to the area near obstacles, not to the whole grid.

Levels are chosen so the curves read well:

- attractive: circles about the goal at evenly spaced radii;
- repulsive: the values of ``Pr`` at evenly spaced clearances ``d = D·f`` inside
  the band, so the steep barrier shows as evenly spaced rings, not a smear;
- composite: quantiles of ``P`` over the free space, capped at the 90 % quantile.

The attractive curves are the circles they are (:mod:`sandbox.report.level_circles`);
the others are traced by contourpy, every level of a potential in one call.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal, cast

import contourpy
import numpy as np
import shapely

from sandbox.core.analysis.field import PotentialField
from sandbox.core.fields.potentials import log_barrier_profile
from sandbox.core.types import Array
from sandbox.report.level_circles import circle_radii, circle_segments, circle_sets

__all__ = [
    "POTENTIALS",
    "FieldGrid",
    "LevelCurves",
    "choose_levels",
    "compute_field",
    "level_curves",
    "level_sets",
    "nearest_curve",
    "simplify_combined",
    "simplify_lines",
]

Potential = Literal["attractive", "repulsive", "composite"]
#: The composite's level curves stop at clearance ``STEEP·D`` (see FieldGrid.mask).
STEEP = 0.2
#: The drawn composite overlay stops at clearance ``DRAWN_STEEP·D``: closer in, the
#: barrier's gradient bends the curves within a grid cell and they come out jagged
#: (the repulsive overlay's rings show the barrier there).
DRAWN_STEEP = 0.5
POTENTIALS: tuple[Potential, ...] = ("attractive", "repulsive", "composite")
#: contourpy's output: per level one array of points and one of line offsets (no
#: Python list of arrays, one array per line, to build and walk).
LINE_TYPE = contourpy.LineType.ChunkCombinedOffset


@dataclass(frozen=True)
class FieldGrid:
    """The potentials sampled at grid nodes ``(y[j], x[i])``, arrays ``(ny, nx)``.

    ``clearance`` is the robot clearance to the nearest obstacle where it is below
    ``D`` (``+∞`` elsewhere); ``blocked`` marks nodes where the robot centre cannot
    be (clearance ≤ 0), where ``pr`` is ``+∞``.  ``field`` is what was sampled,
    ``z`` the height of the slice (3-D) or ``None``.
    """

    x: Array
    y: Array
    pa: Array
    pr: Array
    clearance: Array
    field: PotentialField
    z: float | None = None
    _gens: dict[str, contourpy.ContourGenerator] = dataclasses.field(
        default_factory=dict, repr=False
    )

    @property
    def blocked(self) -> np.ndarray:
        return self.clearance <= 0.0

    def mask(self, potential: Potential, steep: float = STEEP) -> np.ndarray | None:
        """Nodes left out of the level curves of ``potential``.

        The composite's curves stop at clearance ``STEEP·D``: inside that thin shell
        the barrier is so steep that every higher level would crowd into it.
        """
        if potential == "attractive":
            return None
        if potential == "composite":
            return self.clearance < steep * self.field.D
        return self.blocked

    @cached_property
    def composite(self) -> Array:
        return self.pa + self.pr

    def values(self, potential: Potential) -> Array:
        return {"attractive": self.pa, "repulsive": self.pr, "composite": self.composite}[potential]

    @cached_property
    def nodes(self) -> tuple[Array, Array]:
        """The node coordinates as 2-D arrays ``(X, Y)``, shared by every generator."""
        gx, gy = np.meshgrid(self.x, self.y)
        return gx, gy

    def generator(self, potential: Potential, steep: float = STEEP) -> contourpy.ContourGenerator:
        """A cached contourpy generator for ``potential`` (masked by :meth:`mask`).

        Built as :func:`contourpy.contour_generator` builds it (serial, corner mask,
        linear interpolation, one chunk), but from the grid's shared node arrays and
        the boolean mask as it is: no per-generator meshgrid and no masked-array
        pass over ``z`` (masked nodes get a finite ``z`` that nothing reads).
        """
        gen = self._gens.get(f"{potential}@{steep}")
        if gen is None:
            z = self.values(potential)
            mask = self.mask(potential, steep)
            if mask is not None and not mask.any():
                mask = None
            if mask is not None:
                z = np.where(mask, 0.0, z)
            gx, gy = self.nodes
            gen = contourpy.SerialContourGenerator(
                gx, gy, z, cast(Any, mask), corner_mask=True, line_type=LINE_TYPE,
                fill_type=contourpy.FillType.OuterOffset, quad_as_tri=False,
                z_interp=contourpy.ZInterp.Linear, x_chunk_size=0, y_chunk_size=0,
            )  # fmt: skip
            self._gens[f"{potential}@{steep}"] = gen
        return gen


def _grid_axes(lo: Array, hi: Array, resolution: int) -> tuple[Array, Array]:
    span = hi[:2] - lo[:2]
    step = float(max(span)) / max(2, resolution - 1)
    nx = max(2, round(span[0] / step) + 1)
    ny = max(2, round(span[1] / step) + 1)
    return np.linspace(lo[0], hi[0], nx), np.linspace(lo[1], hi[1], ny)


def compute_field(
    field: PotentialField, *, resolution: int = 200, z: float | None = None
) -> FieldGrid:
    """Sample ``Pa`` and ``Pr`` of ``field`` on a grid of about ``resolution`` nodes
    per side over its bounds.

    In 3-D pass the slice height ``z``; shapes that do not reach within ``D + R``
    of the slice are skipped.
    """
    lo, hi = (np.asarray(b, dtype=float) for b in field.bounds)
    xs, ys = _grid_axes(lo, hi, resolution)
    goal = np.asarray(field.goal, dtype=float)
    ex = (xs - goal[0])[None, :]
    ey = (ys - goal[1])[:, None]
    dz2 = 0.0 if z is None or goal.size < 3 else (z - goal[2]) ** 2
    pa = field.k1 * (ex * ex + ey * ey + dz2)
    pr = np.zeros_like(pa)
    clearance = np.full(pa.shape, np.inf)
    reach = field.D + field.radius
    for shape in field.shapes:
        s_lo, s_hi = shape.bounds()
        if z is not None and len(s_lo) > 2 and not (s_lo[2] - reach <= z <= s_hi[2] + reach):
            continue
        i0 = int(np.searchsorted(xs, s_lo[0] - reach, side="left"))
        i1 = int(np.searchsorted(xs, s_hi[0] + reach, side="right"))
        j0 = int(np.searchsorted(ys, s_lo[1] - reach, side="left"))
        j1 = int(np.searchsorted(ys, s_hi[1] + reach, side="right"))
        if i0 >= i1 or j0 >= j1:
            continue
        # The window's nodes as (N, 2|3) points, filled in place (no meshgrid copies).
        cols = 3 if z is not None and shape.dim == 3 else 2
        pts = np.empty((j1 - j0, i1 - i0, cols))
        pts[..., 0] = xs[i0:i1]
        pts[..., 1] = ys[j0:j1, None]
        if cols == 3:
            pts[..., 2] = z
        d = shape.distance(pts.reshape(-1, cols), cutoff=reach).value  # packed once per shape
        d = d.reshape(pts.shape[:2]) - field.radius
        value, _, _ = log_barrier_profile(d, field.D, field.k2, second=False)
        pr[j0:j1, i0:i1] += value
        window = clearance[j0:j1, i0:i1]
        np.minimum(window, np.where(d < field.D, d, np.inf), out=window)
    return FieldGrid(xs, ys, pa, pr, clearance, field, z)


def choose_levels(grid: FieldGrid, potential: Potential, count: int = 16) -> Array:
    """Readable levels for ``potential`` (see the module docstring)."""
    f = grid.field
    if potential == "repulsive":
        fractions = np.linspace(0.9, 0.08, max(2, count // 2))
        levels, _, _ = log_barrier_profile(fractions * f.D, f.D, f.k2)
        return np.unique(levels[np.isfinite(levels) & (levels > 0)])
    if potential == "attractive":
        span = float(max(grid.x[-1] - grid.x[0], grid.y[-1] - grid.y[0]))
        radii = np.arange(1, count + 1) * span / count
        levels = f.k1 * radii**2
        top = float(grid.pa.max())
        return levels[levels < top]
    mask = grid.mask("composite")
    values = grid.composite if mask is None else grid.composite[~mask]
    # Sorted first: numpy's sort is several times faster than the partitions
    # np.quantile makes for 16 quantiles, and the quantiles are the same numbers.
    values = np.sort(values[np.isfinite(values)])
    if values.size < 2:
        return np.zeros(0)
    qs = np.quantile(values, np.linspace(0.0, 0.9, count + 1)[1:])
    qs = np.unique(qs)
    return qs[qs > values[0]]


@dataclass(frozen=True)
class LevelCurves:
    """Level curves of one potential: ``segments (S, 2, 2)`` and each one's level index."""

    potential: str
    levels: Array
    segments: Array
    level_index: np.ndarray

    @property
    def count(self) -> int:
        return int(self.segments.shape[0])


def _combined(answer: object) -> tuple[Array, Array]:
    """One level's ``ChunkCombinedOffset`` answer as ``(points (P, 2), offsets (L + 1,))``."""
    chunks = cast("tuple[list[Array | None], list[Array | None]]", answer)
    points, offsets = chunks[0][0], chunks[1][0]
    if points is None or offsets is None:  # no line at this level
        return np.zeros((0, 2)), np.zeros(1, dtype=np.intp)
    return points, offsets


def _combined_segments(points: Array, offsets: Array) -> Array:
    """``(S, 2, 2)`` segments of the lines ``points[offsets[i]:offsets[i + 1]]``."""
    if points.shape[0] < 2:
        return np.zeros((0, 2, 2))
    inside = np.ones(points.shape[0] - 1, dtype=bool)
    ends = offsets[1:-1].astype(np.intp) - 1
    inside[ends[ends >= 0]] = False  # no segment from one line to the next
    return _pairs(points)[inside]


def _pairs(points: Array) -> Array:
    """Every ``(points[i], points[i + 1])`` as a read-only ``(P - 1, 2, 2)`` view (no copy)."""
    p = np.ascontiguousarray(points)
    s0, s1 = p.strides
    return np.lib.stride_tricks.as_strided(
        p, shape=(p.shape[0] - 1, 2, 2), strides=(s0, s0, s1), writeable=False
    )


def _lines(points: Array, offsets: Array) -> list[Array]:
    """The lines of a combined answer, one array each (``Separate``'s form)."""
    return [points[a:b] for a, b in itertools.pairwise(offsets)]


def _all_levels(answers: Sequence[object]) -> tuple[Array, np.ndarray, np.ndarray]:
    """``multi_lines``' answers (one per level) as one combined answer: ``(points (P, 2),
    offsets (L + 1,), level of each line (L,))``; lines stay in level order."""
    parts = [_combined(a) for a in answers]
    counts = [np.diff(o.astype(np.intp)) for _, o in parts]
    sizes = np.array([len(c) for c in counts], dtype=np.intp)
    points = np.concatenate([p for p, _ in parts])
    offsets = np.zeros(int(sizes.sum()) + 1, dtype=np.intp)
    np.cumsum(np.concatenate(counts), out=offsets[1:])
    line_level = np.repeat(np.arange(len(parts), dtype=np.int32), sizes)
    return points, offsets, line_level


def _by_level(segs: Array, seg_level: np.ndarray, count: int) -> list[Array]:
    """``segs`` (sorted by ``seg_level``) split into one array per level ``0..count-1``."""
    bounds = np.searchsorted(seg_level, np.arange(1, count))
    return np.split(segs, bounds)


def _line_segments(
    points: Array, offsets: np.ndarray, line_level: np.ndarray
) -> tuple[Array, np.ndarray]:
    """Segments of the combined lines and each one's level (lines in level order)."""
    segs = _combined_segments(points, offsets)
    per_line = np.maximum(np.diff(offsets) - 1, 0)
    return segs, np.repeat(line_level, per_line)


def level_curves(grid: FieldGrid, potential: Potential, levels: Array | None = None) -> LevelCurves:
    """The curves of ``potential`` at ``levels`` (default :func:`choose_levels`).

    One contourpy call for every level (``multi_lines``), segments built from its
    combined arrays without a Python loop over lines.
    """
    if levels is None:
        levels = choose_levels(grid, potential)
    levels = np.asarray(levels, dtype=float)
    if levels.size == 0:
        return LevelCurves(potential, levels, np.zeros((0, 2, 2)), np.zeros(0, dtype=np.int32))
    circles = _circles(grid) if potential == "attractive" else None
    if circles is not None:
        segs, idx = circle_segments(circles[0], circle_radii(levels, *circles[1:]), grid.x, grid.y)
        return LevelCurves(potential, levels, segs, idx)
    combined = _all_levels(grid.generator(potential).multi_lines(levels))
    segs, idx = _line_segments(*combined)
    return LevelCurves(potential, levels, segs, idx)


def _circles(grid: FieldGrid) -> tuple[Array, float, float] | None:
    """``(centre, k1, (z − zg)²)`` of the attractive potential's circular level sets
    (:mod:`sandbox.report.level_circles`), as :func:`compute_field` samples ``Pa``."""
    f = grid.field
    if not f.k1 > 0:
        return None
    goal = np.asarray(f.goal, dtype=float)
    dz2 = 0.0 if grid.z is None or goal.size < 3 else float((grid.z - goal[2]) ** 2)
    return goal[:2], float(f.k1), dz2


def simplify_combined(points: Array, offsets: Array, tolerance: float) -> Array:
    """:func:`simplify_lines` of the lines of one combined contourpy answer."""
    line_level = np.zeros(len(offsets) - 1, dtype=np.int32)
    return _simplify_levels(points, np.asarray(offsets, dtype=np.intp), line_level, 1, tolerance)[0]


def _simplify_levels(
    points: Array, offsets: np.ndarray, line_level: np.ndarray, count: int, tolerance: float
) -> list[Array]:
    """Douglas–Peucker segments of every line (one shapely call), split by level."""
    if tolerance <= 0:
        return _by_level(*_line_segments(points, offsets, line_level), count)
    counts = np.diff(offsets)
    use = counts >= 2
    if not use.all():  # points and one-point lines are no curve
        points = points[np.repeat(use, counts)]
        counts, line_level = counts[use], line_level[use]
    if counts.size == 0:
        return [np.zeros((0, 2, 2)) for _ in range(count)]
    geoms = shapely.linestrings(points, indices=np.repeat(np.arange(counts.size), counts))
    simple = shapely.simplify(geoms, tolerance, preserve_topology=False)
    coords, index = shapely.get_coordinates(simple, return_index=True)
    if coords.shape[0] < 2:
        return [np.zeros((0, 2, 2)) for _ in range(count)]
    same = index[1:] == index[:-1]
    return _by_level(_pairs(coords)[same], line_level[index[:-1][same]], count)


def simplify_lines(lines: list[Array], tolerance: float) -> Array:
    """Polylines ``lines`` simplified (Douglas–Peucker, ``tolerance`` m) as segments ``(S, 2, 2)``.

    Contour lines from a grid carry a vertex per cell edge they cross; dropping the
    vertices within ``tolerance`` of the simplified line cuts what a level set
    costs to draw and to send without a visible change at sub-cell tolerances.
    """
    kept = [np.asarray(ln, dtype=float) for ln in lines if len(ln) >= 2]
    if not kept:
        return np.zeros((0, 2, 2))
    counts = np.array([len(ln) for ln in kept], dtype=np.intp)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    return simplify_combined(np.concatenate(kept), offsets, tolerance)


def level_sets(
    grid: FieldGrid, potential: Potential, levels: Array | None = None, tolerance: float = 0.0
) -> tuple[Array, list[Array]]:
    """``(levels, segments per level)``: each level set as one ``(S, 2, 2)`` array.

    One array per level is what the browser draws as one line-segment node.  The
    composite's stop at clearance :data:`DRAWN_STEEP`·D.  Every level's lines are
    simplified in one shapely call.
    """
    if levels is None:
        levels = choose_levels(grid, potential)
    levels = np.asarray(levels, dtype=float)
    if levels.size == 0:
        return levels, []
    circles = _circles(grid) if potential == "attractive" else None
    if circles is not None:
        radii = circle_radii(levels, *circles[1:])
        return levels, circle_sets(circles[0], radii, grid.x, grid.y, tolerance)
    combined = _all_levels(grid.generator(potential, DRAWN_STEEP).multi_lines(levels))
    return levels, _simplify_levels(*combined, levels.size, tolerance)


def nearest_curve(grid: FieldGrid, potential: Potential, level: float, point: Array) -> Array:
    """The connected level curve of ``potential`` at ``level`` nearest to ``point``.

    A level set of ``Pr`` has a component around every obstacle; a controller
    following one (the planned goal of stage B) follows the one it stands on.
    Returns segments ``(S, 2, 2)`` (empty when the level does not occur).  Traced
    by contourpy for every potential (one level, on demand).
    """
    raw = _lines(*_combined(grid.generator(potential).lines(float(level))))
    lines = [np.asarray(ln, dtype=float) for ln in raw if len(ln) >= 2]
    if not lines:
        return np.zeros((0, 2, 2))
    p = np.asarray(point, dtype=float)[:2]
    best = min(lines, key=lambda ln: float(np.min(np.sum((ln - p) ** 2, axis=1))))
    return _pairs(best).copy()
