"""Lemma 2.3.3: a region of attraction of the goal under the standard law.

Definition 10: the centripetal potential threshold ``Pc = min_i P(q*_i)`` over the
local minima ``q*_i`` of ``P`` (2.3.15).  With ``V = Pa + Pr + ½‖v‖²``, the set
``M = {(q, v) : V < Pc}`` is a region of attraction of ``qg`` (when ``qg ∉ Ωo``).
At rest ``V = P``, so the start positions in ``M`` are ``{q : P(q) < Pc}``; that is
the mask computed here, on a regular grid over the workspace bounds.

Without local minima the minimum over an empty set is ``+∞``: every collision-free
state is in ``M``, and :func:`centripetal_threshold` returns ``None`` (the JSON
output's ``null``).

The lemma needs the goal outside every repelling region (``qg ∉ Ω̄o``, i.e. its
clearance ``≥ D``): only then is ``qg`` the global minimum ``P = 0`` that the
sublevel sets of ``V`` shrink to.  With the goal inside a repelling region
``P(qg) > 0`` and the robot comes to rest where ``∇Pa = −∇Pr``, not at ``qg``;
:func:`attraction_obstruction` says so, and callers must then report no region
(:func:`region_of_attraction` computes the sublevel set regardless).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary.search import StationaryPoint
from sandbox.core.types import Array, BoolArray

__all__ = [
    "RegionOfAttraction",
    "attraction_obstruction",
    "centripetal_threshold",
    "region_of_attraction",
]


def attraction_obstruction(field: PotentialField, names: Sequence[str] | None = None) -> str | None:
    """Why Lemma 2.3.3 gives no region of attraction for ``field``; ``None`` if it applies.

    The lemma assumes ``qg ∉ Ω̄o``: the goal's clearance to every obstacle is at
    least ``D``.  ``names`` labels the obstacles in the message (default: indices).
    """
    goal = np.asarray(field.goal, dtype=float)[None, :]
    if not field.shapes:
        return None
    d = field.distances(goal).value[0]
    if float(d.min()) >= field.D:
        return None
    labels = list(names) if names is not None else [str(i) for i in range(len(field.shapes))]
    if float(d.min()) <= 0.0:
        hit = ", ".join(labels[i] for i in np.flatnonzero(d <= 0.0))
        return (
            f"the goal is inside (or touching) obstacle {hit}: Lemma 2.3.3 needs qg outside "
            "every obstacle and its repelling region"
        )
    hit = ", ".join(f"{labels[i]} (clearance {d[i]:.4g} m)" for i in np.flatnonzero(d < field.D))
    p = float(field.potential(goal)[0])
    return (
        f"the goal lies inside the repelling region of obstacle {hit} < D = {field.D:g} m: "
        f"P(qg) = {p:.4g} > 0, so qg is not the minimum of P and Lemma 2.3.3 (which needs "
        "qg outside every repelling region) gives no region of attraction"
    )


def centripetal_threshold(points: Iterable[StationaryPoint]) -> float | None:
    """``Pc`` (2.3.15): the lowest potential among the local minima, ``None`` if none."""
    values = [p.potential for p in points if p.kind == "local_minimum"]
    return float(min(values)) if values else None


@dataclass(frozen=True)
class RegionOfAttraction:
    """``M`` at rest on a grid.

    Attributes:
        axes: per-dimension grid coordinates.
        mask: boolean array of shape ``(len(axes[0]), len(axes[1])[, …])``
            (``indexing="ij"``): ``P(q) < Pc`` and collision-free.
        free: the collision-free cells (clearance > 0).
        potential: ``P`` on the grid (``+∞`` inside obstacles).
        threshold: ``Pc`` (``None``: no local minimum, ``M`` is all free space).
    """

    axes: tuple[Array, ...]
    mask: BoolArray
    free: BoolArray
    potential: Array
    threshold: float | None

    @property
    def fraction(self) -> float:
        """Share of the free cells that lie in ``M``."""
        n = int(self.free.sum())
        return float(self.mask.sum()) / n if n else 0.0

    def contains(self, q: Array, field: PotentialField) -> BoolArray:
        """Exact membership of points ``(N, dim)`` at rest (not the grid)."""
        p = field.potential(np.asarray(q, dtype=float))
        if self.threshold is None:
            return np.isfinite(p)
        return p < self.threshold


def region_of_attraction(
    field: PotentialField, threshold: float | None, *, resolution: int | None = None
) -> RegionOfAttraction:
    """``{q : P(q) < Pc}`` on a grid over ``field.bounds`` (default 128² or 48³ cells).

    This is the lemma's ``M`` only where :func:`attraction_obstruction` is ``None``.
    """
    res = resolution if resolution is not None else (128 if field.dim == 2 else 48)
    axes, pts = field.grid(res)
    shape = tuple(len(a) for a in axes)
    p = field.potential(pts).reshape(shape)
    free = np.isfinite(p)
    mask = free.copy() if threshold is None else (p < threshold) & free
    return RegionOfAttraction(tuple(axes), mask, free, p, threshold)
