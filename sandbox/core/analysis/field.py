"""The composite potential a robot sees, frozen at one instant, for the analyses.

``P(q) = Pa(q) + Σ_i Pri(q)`` with ``Pa = k1‖q − qg‖²`` (2.1.3) and the log barrier
``Pri`` (2.1.5) of gain ``k2`` and range ``D`` on the robot's clearance
``d_i = dist(q, Ω_oi) − R``.  Everything is vectorised over ``(N, dim)`` points and
comes from :mod:`sandbox.core.potentials` and :mod:`sandbox.core.geometry`, so the
analyses see exactly the field the controllers use.

:func:`field_gains` is the one rule for which of a controller's gains define that
field; the analyses, the basin maps and the UI overlays all use it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sandbox.core.geometry import Distance, Shape
from sandbox.core.packed import PackedObstacles
from sandbox.core.potentials import Field, attractive, composite, repulsive
from sandbox.core.types import Array, BoolArray
from sandbox.core.world import World

__all__ = ["FIELD_DEFAULTS", "FieldSample", "PotentialField", "field_gain_sources", "field_gains"]

#: The §2.4 values (pfm's defaults), for controllers that lack a field gain.
FIELD_DEFAULTS: dict[str, float] = {"k1": 1.0, "k2": 100.0, "D": 1.5}

#: Where each field gain may come from, in order: ``(name, factor)`` with the
#: field gain ``= factor · controller gain``.  ``Pa = (ka/2)‖q − qg‖²`` (4.3.5) is
#: ``k1‖q − qg‖²`` with ``k1 = ka/2``; ``kr`` (Ch. 3/4) is the repulsive gain of its
#: chapters; ``Di`` is the thesis's per-obstacle range.
_FIELD_SOURCES: dict[str, tuple[tuple[str, float], ...]] = {
    "k1": (("k1", 1.0), ("ka", 0.5)),
    "k2": (("k2", 1.0), ("kr", 1.0)),
    # Ch. 5 has no potential: its ``D`` is the stopping distance at the target and
    # ``ko`` a steering gain, so a polar law's field is drawn with ``Do`` (where it
    # starts avoiding) and the default k2.
    "D": (("Do", 1.0), ("D", 1.0), ("Di", 1.0)),
}


def _lookup(params: object, name: str) -> float | None:
    value = params.get(name) if isinstance(params, Mapping) else getattr(params, name, None)
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    v = float(value)
    return v if math.isfinite(v) and v > 0.0 else None


def field_gain_sources(controller_params: object) -> dict[str, str]:
    """For ``k1``, ``k2``, ``D``: the controller gain each is taken from.

    Values are ``"k1"``, ``"ka/2"``, ``"kr"``, … or ``"default"`` (:data:`FIELD_DEFAULTS`).
    """
    out = {}
    for gain, sources in _FIELD_SOURCES.items():
        out[gain] = "default"
        for name, factor in sources:
            if _lookup(controller_params, name) is not None:
                out[gain] = name if factor == 1.0 else f"{name}/{round(1 / factor):d}"
                break
    return out


def field_gains(controller_params: object) -> tuple[dict[str, float], tuple[str, ...]]:
    """The Ch. 2 field gains ``{k1, k2, D}`` a controller's parameters describe.

    ``controller_params`` is a parameter object (attributes) or a mapping of gains
    by thesis name.  The rule: ``k1`` from ``k1``, else ``ka/2`` (``Pa = (ka/2)‖·‖²``,
    4.3.5); ``k2`` from ``k2`` or ``kr``; ``D`` from ``Do`` (Ch. 5's avoidance distance), ``D`` or ``Di``; only
    finite positive numbers count.  A gain found nowhere takes pfm's default
    (:data:`FIELD_DEFAULTS`); the second value names those, in ``k1, k2, D`` order.
    """
    gains: dict[str, float] = {}
    defaulted: list[str] = []
    for gain, sources in _FIELD_SOURCES.items():
        for name, factor in sources:
            v = _lookup(controller_params, name)
            if v is not None:
                gains[gain] = factor * v
                break
        else:
            gains[gain] = FIELD_DEFAULTS[gain]
            defaulted.append(gain)
    return gains, tuple(defaulted)


@dataclass(frozen=True)
class FieldSample:
    """``Pa``, ``Pr`` and ``P`` at ``N`` points, with the clearances ``(N, M)``."""

    points: Array
    attractive: Field
    repulsive: Field
    total: Field
    clearance: Array
    D: float

    @property
    def min_clearance(self) -> Array:
        """``(N,)`` clearance to the nearest obstacle (``+∞`` without obstacles)."""
        if self.clearance.shape[1] == 0:
            return np.full(self.clearance.shape[0], np.inf)
        return self.clearance.min(axis=1)

    @property
    def active(self) -> BoolArray:
        """``(N, M)``: inside obstacle ``i``'s repelling region ``0 < d_i < D``."""
        return self.clearance < self.D


@dataclass(frozen=True)
class PotentialField:
    """The standard field of Ch. 2 for one robot.

    Attributes:
        shapes: obstacles placed at the analysis time.
        goal: ``(dim,)`` the robot's target ``qg``.
        k1, k2, D: the gains of (2.1.3) and (2.1.5).
        radius: the robot radius ``R`` subtracted from every distance.
        bounds: ``(lo, hi)`` of the workspace, ``(dim,)`` each.
    """

    shapes: tuple[Shape, ...]
    goal: Array
    k1: float
    k2: float
    D: float
    radius: float
    bounds: tuple[Array, Array]

    @property
    def dim(self) -> int:
        return int(np.asarray(self.goal).shape[0])

    @classmethod
    def from_world(
        cls,
        world: World,
        target: str,
        *,
        k1: float,
        k2: float,
        D: float,
        radius: float,
        t: float = 0.0,
    ) -> PotentialField:
        """The field robot with target ``target`` sees at time ``t``."""
        shapes, _, _ = world.shapes_at(t)
        goal = np.asarray(world.targets[target].at(t).position, dtype=float)
        lo, hi = (np.asarray(b, dtype=float) for b in world.bounds)
        return cls(tuple(shapes), goal, float(k1), float(k2), float(D), float(radius), (lo, hi))

    @classmethod
    def of(
        cls,
        shapes: Sequence[Shape],
        goal: Sequence[float],
        *,
        k1: float = 1.0,
        k2: float = 100.0,
        D: float = 1.5,
        radius: float = 0.0,
        bounds: tuple[Sequence[float], Sequence[float]] | None = None,
    ) -> PotentialField:
        """Convenience constructor; ``bounds`` default to the obstacles' box grown by ``3D``."""
        g = np.asarray(goal, dtype=float)
        if bounds is None:
            boxes = [s.bounds() for s in shapes] or [(g, g)]
            lo = np.minimum(g, np.min([b[0] for b in boxes], axis=0)) - 3 * (D + radius)
            hi = np.maximum(g, np.max([b[1] for b in boxes], axis=0)) + 3 * (D + radius)
        else:
            lo, hi = (np.asarray(b, dtype=float) for b in bounds)
        return cls(tuple(shapes), g, float(k1), float(k2), float(D), float(radius), (lo, hi))

    @cached_property
    def packed(self) -> PackedObstacles:
        """The obstacles packed once for every query of this field."""
        return PackedObstacles.from_shapes(self.shapes, self.dim)

    def distances(self, q: Array, *, hessian: bool = False) -> Distance:
        """Robot clearances ``(N, M)``; exact within ``D`` of every obstacle."""
        dist = self.packed.distance(q, hessian=hessian, cutoff=self.D + self.radius)
        value = dist.value
        value -= self.radius  # this call owns the answer
        return dist

    def sample(self, q: Array, *, hessian: bool = False) -> FieldSample:
        """``Pa``, ``Pr``, ``P`` (value, gradient and optionally Hessian) at ``q``."""
        q = np.asarray(q, dtype=float)
        dist = self.distances(q, hessian=hessian)
        pa = attractive(q, self.goal, self.k1, hessian=hessian)
        pr = repulsive(dist, self.D, self.k2, hessian=hessian)
        return FieldSample(q, pa, pr, composite(pa, pr), dist.value, self.D)

    def potential(self, q: Array) -> Array:
        """``P(q)`` ``(N,)``; ``+∞`` inside obstacles."""
        return self.sample(q).total.value

    def clearance(self, q: Array) -> Array:
        """``(N,)`` robot clearance to the nearest obstacle (exact below ``D``)."""
        if not self.shapes:
            return np.full(np.asarray(q).shape[0], np.inf)
        return self.distances(np.asarray(q, dtype=float)).value.min(axis=1)

    def grid(self, resolution: int | Sequence[int]) -> tuple[list[Array], Array]:
        """Axes and ``(n1·…·nd, dim)`` points of a regular grid over ``bounds``.

        Points are ordered with the last axis fastest after transposing to
        ``indexing="ij"``: ``points.reshape(*shape, dim)[i, j]`` is ``(x_i, y_j)``.
        """
        lo, hi = self.bounds
        res = [int(resolution)] * self.dim if np.isscalar(resolution) else list(resolution)  # type: ignore[arg-type]
        axes = [np.linspace(lo[k], hi[k], res[k]) for k in range(self.dim)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return axes, np.stack([m.ravel() for m in mesh], axis=1)
