"""Geometry for drawing: extruded obstacle meshes, outlines and rings.

Pure numpy/shapely, no viser.  Meshes are in the obstacle's *local* frame (its
reference point at the origin) so a drag only moves the scene node.
"""

from __future__ import annotations

import numpy as np
import shapely

from sandbox.core.geometry import Box, Circle, Polygon, Rectangle, Shape, Sphere
from sandbox.core.types import Array

__all__ = [
    "box_edges",
    "circle_ring",
    "extrude",
    "geometry_outline",
    "obstacle_mesh",
    "polyline_segments",
    "region_outline",
    "scale_bar",
    "xyz",
]


def extrude(geom: shapely.Geometry, height: float) -> tuple[Array, np.ndarray]:
    """A closed prism ``0 ≤ z ≤ height`` over a (multi)polygon: ``(V, 3)``, ``(F, 3)``.

    Caps come from shapely's constrained Delaunay triangulation (holes and concave
    outlines are respected); walls are one quad per boundary edge.
    """
    verts: list[Array] = []
    faces: list[np.ndarray] = []
    base = 0
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(geom))
    for tri in tris:
        xy = np.asarray(tri.exterior.coords, dtype=float)[:3]
        # Counter-clockwise seen from +z for the top cap.
        if (xy[1, 0] - xy[0, 0]) * (xy[2, 1] - xy[0, 1]) - (xy[1, 1] - xy[0, 1]) * (
            xy[2, 0] - xy[0, 0]
        ) < 0:
            xy = xy[::-1]
        top = np.column_stack([xy, np.full(3, height)])
        bot = np.column_stack([xy[::-1], np.zeros(3)])
        verts += [top, bot]
        faces += [
            np.array([[base, base + 1, base + 2]]),
            np.array([[base + 3, base + 4, base + 5]]),
        ]
        base += 6
    oriented = shapely.orient_polygons(geom, exterior_cw=False)
    for part in shapely.get_parts(oriented):
        for ring in shapely.get_rings(part):
            xy = np.asarray(ring.coords, dtype=float)
            a, b = xy[:-1], xy[1:]
            n = len(a)
            quad = np.concatenate(
                [
                    np.column_stack([a, np.zeros(n)]),
                    np.column_stack([b, np.zeros(n)]),
                    np.column_stack([b, np.full(n, height)]),
                    np.column_stack([a, np.full(n, height)]),
                ]
            )
            i = np.arange(n) + base
            faces.append(np.column_stack([i, i + n, i + 2 * n]))
            faces.append(np.column_stack([i, i + 2 * n, i + 3 * n]))
            verts.append(quad)
            base += 4 * n
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32)
    return np.concatenate(verts), np.concatenate(faces).astype(np.uint32)


def obstacle_mesh(shape: Shape, height: float, tolerance: float = 0.0) -> tuple[Array, np.ndarray]:
    """The 2-D obstacle ``shape`` extruded to ``height``, centred on its reference.

    ``tolerance`` (m) simplifies the outline first (a circle's many-sided polygon
    needs far fewer sides on screen), which keeps the mesh small on the wire.
    """
    ref = np.asarray(shape.reference, dtype=float)
    geom = shapely.transform(shape.to_shapely(), lambda xy: xy - ref)
    if tolerance > 0:
        geom = shapely.simplify(geom, tolerance, preserve_topology=True)
    return extrude(geom, height)


def xyz(p: Array, z: float = 0.0) -> Array:
    """A scene position ``(3,)``: a 2-D point lifted to height ``z``, a 3-D one as is."""
    p = np.asarray(p, dtype=float)
    return np.array([p[0], p[1], z]) if p.shape[0] == 2 else p[:3].copy()


def polyline_segments(xy: Array, z: float = 0.0) -> Array:
    """Consecutive points ``(n, 2|3)`` as line segments ``(n − 1, 2, 3)``."""
    xy = np.asarray(xy, dtype=float)
    if xy.shape[1] == 2:
        xy = np.column_stack([xy, np.full(len(xy), z)])
    if len(xy) < 2:
        return np.zeros((0, 2, 3))
    return np.stack([xy[:-1], xy[1:]], axis=1)


def geometry_outline(geom: shapely.Geometry, z: float = 0.0) -> Array:
    """Every boundary ring of a (multi)polygon as segments ``(S, 2, 3)``."""
    segs = [
        polyline_segments(np.asarray(ring.coords, dtype=float), z)
        for part in shapely.get_parts(geom)
        if not part.is_empty
        for ring in shapely.get_rings(part)
    ]
    return np.concatenate(segs) if segs else np.zeros((0, 2, 3))


def circle_ring(radius: float, z: float = 0.0, n: int = 72) -> Array:
    """A circle of ``radius`` about the origin in the plane ``z``, ``(n, 2, 3)``."""
    a = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return polyline_segments(np.column_stack([radius * np.cos(a), radius * np.sin(a)]), z)


def box_edges(half: Array) -> Array:
    """The 12 edges of the box ``[−half, half]``, ``(12, 2, 3)``."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    corners *= np.asarray(half, dtype=float)
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    return np.array([[corners[i], corners[j]] for i, j in edges])


def region_outline(shape: Shape, reach: float, z: float = 0.0, tolerance: float = 0.0) -> Array:
    """Outline of the repelling region ``{q : dist(q, shape) < reach}``, local frame.

    2-D: the shapely buffer of the shape by ``reach`` (simplified to ``tolerance``
    m).  3-D: three great circles of the grown sphere, or the edges of the box
    grown by ``reach``.
    """
    ref = np.asarray(shape.reference, dtype=float)
    if isinstance(shape, (Circle, Rectangle, Polygon)):
        geom = shapely.transform(shape.to_shapely(), lambda xy: xy - ref).buffer(
            reach, quad_segs=16
        )
        if tolerance > 0:
            geom = shapely.simplify(geom, tolerance, preserve_topology=True)
        return geometry_outline(geom, z)
    if isinstance(shape, Sphere):
        r = shape.radius + reach
        ring = circle_ring(r)
        rot_x = ring[..., [0, 2, 1]]
        rot_y = ring[..., [2, 0, 1]]
        return np.concatenate([ring, rot_x, rot_y])
    if isinstance(shape, Box):
        return box_edges(np.asarray(shape.size, dtype=float) / 2.0 + reach)
    lo, hi = shape.bounds()
    return box_edges((np.asarray(hi) - np.asarray(lo)) / 2.0 + reach)


def scale_bar(lo: Array, hi: Array, z: float = 0.0) -> tuple[Array, float]:
    """A 1-2-5 length about a fifth of the scene, drawn just below its lower-left corner.

    Returns segments ``(3, 2, 3)`` (the bar and its end ticks) and the length (m).
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    span = float(np.max(hi[:2] - lo[:2]))
    raw = span / 5.0
    mag = 10.0 ** np.floor(np.log10(raw))
    length = float(max(m * mag for m in (1.0, 2.0, 5.0) if m * mag <= raw))
    y = lo[1] - 0.03 * span
    x0, x1, tick = lo[0], lo[0] + length, 0.008 * span
    segs = np.array(
        [
            [[x0, y, z], [x1, y, z]],
            [[x0, y - tick, z], [x0, y + tick, z]],
            [[x1, y - tick, z], [x1, y + tick, z]],
        ]
    )
    return segs, length
