"""The field figure of ``reactive-sandbox bench`` and the browser bench: a 200×200
field with the level curves of its three potentials, among 10 random polygons."""

from __future__ import annotations

import statistics
import time

import numpy as np

from sandbox.core.analysis.field import PotentialField
from sandbox.core.geometry import Polygon
from sandbox.report.field_grid import POTENTIALS, compute_field, level_curves

__all__ = ["bench_field", "random_polygons"]


def random_polygons(n: int = 10, *, extent: float = 45.0, seed: int = 0) -> list[Polygon]:
    """``n`` random star-shaped 8-gons (some concave) spread over a square scene."""
    rng = np.random.default_rng(seed)
    out: list[Polygon] = []
    for _ in range(n):
        c = rng.uniform(0.1 * extent, 0.9 * extent, 2)
        ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, 8))
        r = rng.uniform(0.03, 0.07, 8) * extent
        pts = c + np.column_stack([r * np.cos(ang), r * np.sin(ang)])
        out.append(Polygon(tuple(map(tuple, pts))))
    return out


def bench_field(
    n_obstacles: int = 10, resolution: int = 200, repeats: int = 30
) -> dict[str, float]:
    """Median and p90 ms of :func:`compute_field` + level curves of every potential.

    CPU time of this process (``time.process_time``), as ``reactive-sandbox bench``
    measures: other load on the machine inflates it less than the wall clock.
    """
    shapes = tuple(random_polygons(n_obstacles))
    field = PotentialField.of(
        shapes, (27.5, 28.0), k1=1.0, k2=100.0, D=1.5, radius=0.5, bounds=((0.0, 0.0), (45.0, 45.0))
    )
    times, field_ms = [], []
    segments = 0
    for _ in range(repeats):
        start = time.process_time()
        grid = compute_field(field, resolution=resolution)
        mid = time.process_time()
        segments = sum(level_curves(grid, p).count for p in POTENTIALS)
        end = time.process_time()
        times.append((end - start) * 1e3)
        field_ms.append((mid - start) * 1e3)
    return {
        "median_ms": statistics.median(times),
        "p90_ms": float(np.percentile(times, 90)),
        "field_only_median_ms": statistics.median(field_ms),
        "segments": float(segments),
        "grid": float(grid.pa.size),
    }
