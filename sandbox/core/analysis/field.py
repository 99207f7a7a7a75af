"""The composite potential a robot sees, frozen at one instant, for the analyses.

``P(q) = Pa(q) + Σ_i Pri(q)`` with ``Pa = k1‖q − qg‖²`` (2.1.3) and the log barrier
``Pri`` (2.1.5) of gain ``k2`` and range ``D`` on the robot's clearance
``d_i = dist(q, Ω_oi) − R``.  Everything is vectorised over ``(N, dim)`` points and
comes from :mod:`sandbox.core.fields.potentials` and :mod:`sandbox.core.geometry`, so the
analyses see exactly the field the controllers use.

:func:`controller_field` asks the controller's spec which field it descends
(``ControllerSpec.field``); the analyses, the basin maps and the UI overlays all
use it, so no table of gain names lives here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
from pydantic import ValidationError

from sandbox.core.analysis import field_compiled
from sandbox.core.compiled import numba_enabled
from sandbox.core.controllers import CONTROLLERS, ControllerSpec
from sandbox.core.controllers.common import FieldGains
from sandbox.core.controllers.registry import FieldSpec
from sandbox.core.fields.barrier_compiled import field_values
from sandbox.core.fields.potentials import Field, attractive, composite, repulsive
from sandbox.core.geometry import Distance, Shape
from sandbox.core.geometry.packed import PackedObstacles
from sandbox.core.types import Array, BoolArray
from sandbox.core.world import World

__all__ = [
    "FIELD_DEFAULTS",
    "LOCAL_FROM",
    "PAIR_BLOCK",
    "FieldSample",
    "PotentialField",
    "controller_field",
    "controller_spec",
    "field_gain_sources",
    "field_gains",
]

IntArray = npt.NDArray[np.intp]

#: Point-obstacle pairs per block of the per-point queries (:meth:`PotentialField.values`,
#: :meth:`~PotentialField.potential`, :meth:`~PotentialField.clearance`,
#: :meth:`~PotentialField.parts`): their ``(N, M)`` work arrays stay a few MB
#: whatever the number of points and obstacles (issue #15: 10,000 circles once
#: asked for seeds × obstacles at once).
PAIR_BLOCK = 1 << 18
#: From this many obstacles on, the per-point queries evaluate each tile of points
#: against the obstacles within ``D + R`` of the tile only (the others add nothing
#: to ``P``); below it, every query is one call over every obstacle, as before.
LOCAL_FROM = 64

#: The §2.4 values (pfm's defaults, :class:`FieldGains`), for a controller without a field.
FIELD_DEFAULTS: dict[str, float] = {
    name: float(FieldGains.model_fields[name].default) for name in ("k1", "k2", "D")
}


def _spec_for(params: object, kind: str | None) -> tuple[ControllerSpec | None, object]:
    """The controller spec ``params`` belong to, and ``params`` as its parameter model.

    A parameter object names its controller by its type; a mapping of gains needs
    ``kind``.
    """
    spec = controller_spec(params, kind)
    if spec is not None and type(params) is spec.params:
        return spec, params
    if spec is None or not isinstance(params, Mapping):
        return None, params
    try:
        return spec, spec.params(**params)
    except (ValidationError, TypeError):
        return spec, spec.params.model_construct(**params)


def controller_spec(params: object, kind: str | None = None) -> ControllerSpec | None:
    """The spec of the controller ``params`` belong to (by type), else of ``kind``."""
    spec = next((c for c in CONTROLLERS.values() if type(params) is c.params), None)
    return spec if spec is not None or kind is None else CONTROLLERS.get(kind)


def controller_field(params: object, kind: str | None = None) -> FieldSpec:
    """The field (2.1.3) + (2.1.5) a controller descends: its spec's ``field``.

    ``params`` is the controller's parameter object, or a mapping of its gains
    with ``kind`` naming the controller.  A controller that declares no field,
    an unknown parameter object, or a field gain that is not a finite positive
    number, takes :data:`FIELD_DEFAULTS` (``sources`` says ``"default"``).
    """
    spec, p = _spec_for(params, kind)
    fs = spec.field(p) if spec is not None else None
    if fs is None:
        k1, k2, D = (FIELD_DEFAULTS[k] for k in ("k1", "k2", "D"))
        return FieldSpec(k1, k2, D, sources=dict.fromkeys(FIELD_DEFAULTS, "default"))
    gains = {"k1": fs.k1, "k2": fs.k2, "D": fs.D}
    sources = {k: fs.sources.get(k, k) for k in gains}
    for name, value in gains.items():
        if not (math.isfinite(value) and value > 0.0):
            gains[name], sources[name] = FIELD_DEFAULTS[name], "default"
    return FieldSpec(gains["k1"], gains["k2"], gains["D"], sources, fs.indicative)


def field_gain_sources(controller_params: object, kind: str | None = None) -> dict[str, str]:
    """For ``k1``, ``k2``, ``D``: the controller gain each is taken from (or ``"default"``)."""
    return dict(controller_field(controller_params, kind).sources)


def field_gains(
    controller_params: object, kind: str | None = None
) -> tuple[dict[str, float], tuple[str, ...]]:
    """The gains ``{k1, k2, D}`` of :func:`controller_field` and those defaulted."""
    fs = controller_field(controller_params, kind)
    gains = {"k1": fs.k1, "k2": fs.k2, "D": fs.D}
    return gains, tuple(k for k in gains if fs.sources.get(k) == "default")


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

    def parts(self, q: Array) -> list[tuple[IntArray | slice, PotentialField, IntArray | None]]:
        """``(rows, field, columns)``: ``q[rows]`` evaluated by ``field`` gives their answers.

        Each part holds at most :data:`PAIR_BLOCK` point-obstacle pairs, so memory
        stays bounded whatever the number of points and obstacles.  Below
        :data:`LOCAL_FROM` obstacles the parts are row blocks of this field (one
        part when ``N·M`` fits: a small scene is one call, as before); from it on,
        points are grouped by tiles of side ``2(D + R)`` and each tile is answered by
        the sub-field of the obstacles within ``D + R`` of it, whose ``columns`` are
        their indices here.  ``P``, ``∇P`` and ``∇²P`` then agree to rounding (the
        barrier sums fewer zeros) and clearances are exact below ``D`` (beyond, a
        point may see ``+∞``).
        """
        n = q.shape[0]
        if len(self.shapes) < LOCAL_FROM or n == 0:
            rows = max(1, PAIR_BLOCK // max(len(self.shapes), 1))
            if n <= rows:
                return [(slice(0, n), self, None)]
            return [(slice(s, min(s + rows, n)), self, None) for s in range(0, n, rows)]
        side = 2.0 * (self.D + self.radius)
        keys = np.floor((q - self.bounds[0]) / side).astype(np.int64)
        order = np.lexsort(keys.T[::-1])
        sk = keys[order]
        cut = np.flatnonzero(np.any(sk[1:] != sk[:-1], axis=1)) + 1
        out: list[tuple[IntArray | slice, PotentialField, IntArray | None]] = []
        for group in np.split(order, cut):
            sub, cols = self._tile(tuple(int(k) for k in keys[group[0]]), side)
            rows = max(1, PAIR_BLOCK // max(len(sub.shapes), 1))
            out.extend((group[s : s + rows], sub, cols) for s in range(0, group.size, rows))
        return out

    def _tile(self, key: tuple[int, ...], side: float) -> tuple[PotentialField, IntArray]:
        """The sub-field of the obstacles within ``D + R`` of tile ``key`` (cached)."""
        cache: dict[tuple[int, ...], tuple[PotentialField, IntArray]] = self.__dict__.setdefault(
            "_tiles", {}
        )
        hit = cache.get(key)
        if hit is None:
            reach = self.D + self.radius
            lo = self.bounds[0] + np.asarray(key, dtype=float) * side - reach
            hi = lo + side + 2.0 * reach
            near = np.all((self.packed.lo <= hi) & (self.packed.hi >= lo), axis=1)
            cols = np.flatnonzero(near)
            sub = PotentialField(
                tuple(self.shapes[j] for j in cols),
                self.goal, self.k1, self.k2, self.D, self.radius, self.bounds,
            )  # fmt: skip
            hit = cache[key] = (sub, cols)
        return hit  # type: ignore[no-any-return]

    def values(self, q: Array) -> tuple[Array, Array, Array]:
        """``(P, ∇P, min clearance)`` at ``q``: :meth:`sample`'s numbers, leaner.

        Compiled in one kernel when numba is available (the same bits as
        :meth:`sample`, which stays the reference); for the many small batches of
        the kink-minimum descent.  Evaluated in :meth:`parts`.
        """
        q = np.asarray(q, dtype=float)
        m = len(self.shapes)
        if m < LOCAL_FROM and q.shape[0] <= max(1, PAIR_BLOCK // max(m, 1)):
            return self._values(q)  # parts() would be this one block
        parts = self.parts(q)
        if len(parts) == 1 and parts[0][1] is self:
            return self._values(q)
        value, grad = np.empty(q.shape[0]), np.empty_like(q)
        clear = np.empty(q.shape[0])
        for rows, sub, _ in parts:
            value[rows], grad[rows], clear[rows] = sub._values(q[rows])
        return value, grad, clear

    def _values(self, q: Array) -> tuple[Array, Array, Array]:
        if not numba_enabled():
            s = self.sample(q)
            return s.total.value, s.total.gradient, s.min_clearance
        goal = np.asarray(self.goal, dtype=float)
        packed = self.packed
        if packed.m and packed.exact_for(q.shape[0]):  # one kernel for every kind
            args = self.__dict__.get("_kernel_args")
            if args is None:
                args = self.__dict__.setdefault("_kernel_args", field_compiled.kernel_args(packed))
            value, normal, ratio = field_compiled.clearances(q, args, packed.m, self.radius, self.D)
            return field_values(q, goal, self.k1, value, normal, self.D, self.k2, ratio)
        dist = self.distances(q)
        return field_values(q, goal, self.k1, dist.value, dist.normal, self.D, self.k2)

    def potential(self, q: Array) -> Array:
        """``P(q)`` ``(N,)``; ``+∞`` inside obstacles (in :meth:`parts`)."""
        return self.values(q)[0]

    def clearance(self, q: Array) -> Array:
        """``(N,)`` robot clearance to the nearest obstacle (exact below ``D``; in :meth:`parts`)."""
        q = np.asarray(q, dtype=float)
        out = np.full(q.shape[0], np.inf)
        for rows, sub, _ in self.parts(q) if self.shapes else []:
            if sub.shapes:
                out[rows] = sub.distances(q[rows]).value.min(axis=1)
        return out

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
