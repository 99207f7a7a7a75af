"""Artificial potentials: value, gradient and Hessian, vectorised over points.

- Attractive ``Pa(q) = k‖q − qg‖²`` (2.1.3); the ``(ka/2)‖q − qg‖²`` form of (4.3.5)
  is the same with ``k = ka/2``.
- Repulsive log barrier (2.1.5): ``Pr = kr(ln(D/d) − (D − d)/D)`` for ``0 < d < D``,
  ``0`` for ``d ≥ D`` and ``+∞`` for ``d ≤ 0``, with ``d`` the clearance.
- Khatib's repulsion (Ch. 1): ``Ur = ½η(1/ρ − 1/ρ0)²`` for ``ρ ≤ ρ0``, else 0.
- The smooth sensor saturation of (3.2.1)–(3.2.3).

The radial profiles (:mod:`sandbox.core.fields.profiles`, re-exported here) return the
value and the first two derivatives with respect to the clearance; :func:`repulsive`
lifts them to space with the chain rule
``∇Pr = Pr'(d)∇d`` and ``∇²Pr = Pr''(d)∇d∇dᵀ + Pr'(d)∇²d``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

import numpy as np

from sandbox.core.compiled import numba_enabled
from sandbox.core.fields.barrier_compiled import log_barrier_sum
from sandbox.core.fields.profiles import khatib_profile, log_barrier_profile
from sandbox.core.geometry import Distance
from sandbox.core.types import Array

__all__ = [
    "Barrier",
    "Field",
    "attractive",
    "bump",
    "composite",
    "khatib_profile",
    "log_barrier_profile",
    "repulsive",
    "saturated_distance",
    "smooth_step_g",
]

Barrier = Literal["log", "khatib"]


@dataclass(frozen=True)
class Field:
    """A scalar potential sampled at ``N`` points."""

    value: Array  # (N,)
    gradient: Array  # (N, dim)
    hessian: Array | None = None  # (N, dim, dim)


def attractive(q: Array, goal: Array, k: float, *, hessian: bool = False) -> Field:
    """``Pa = k‖q − qg‖²`` (2.1.3) at points ``q`` ``(N, dim)``; goal ``(dim,)`` or ``(N, dim)``."""
    e = q - goal
    value = k * np.add.reduce(e * e, axis=1)
    grad = 2.0 * k * e
    hess = None
    if hessian:
        n, dim = q.shape
        hess = np.broadcast_to(2.0 * k * np.eye(dim), (n, dim, dim)).copy()
    return Field(value, grad, hess)


def repulsive(
    dist: Distance,
    D: float,
    kr: float,
    *,
    barrier: Barrier = "log",
    hessian: bool = False,
) -> Field:
    """Sum over obstacles of the repulsion, from clearances ``dist`` of shape ``(N, M)``.

    ``dist.value`` must already be the robot's clearance (obstacle distance minus
    the robot radius).  ``dist.normal`` is ``∇d`` ``(N, M, dim)``.
    """
    if barrier == "log" and not hessian and numba_enabled():
        total, grad = log_barrier_sum(dist.value, dist.normal, 0.0, D, kr)
        return Field(total, grad, None)
    if barrier == "log":
        value, d1, d2 = log_barrier_profile(dist.value, D, kr, second=hessian)
    else:
        value, d1, d2 = khatib_profile(dist.value, rho0=D, eta=kr)
    total = value.sum(axis=1)
    n, m, dim = dist.normal.shape
    grad = np.add.reduce(d1[:, :, None] * dist.normal, axis=1)  # the kernel's order
    hess = None
    if hessian:
        assert d2 is not None
        nn = np.matmul((d2[:, :, None] * dist.normal).transpose(0, 2, 1), dist.normal)
        if dist.hessian is not None:
            flat = dist.hessian.reshape(n, m, dim * dim)
            nn = nn + np.matmul(d1[:, None, :], flat).reshape(n, dim, dim)
        hess = nn
    return Field(total, grad, hess)


def composite(attract: Field, repel: Field) -> Field:
    """``P = Pa + Σ Pri`` (2.1.7 sets its gradient to zero at stationary points)."""
    hess = None
    if attract.hessian is not None and repel.hessian is not None:
        hess = attract.hessian + repel.hessian
    return Field(attract.value + repel.value, attract.gradient + repel.gradient, hess)


def bump(x: Array, a: float, b: float) -> Array:
    """``f(x) = exp(−1/(x − a) + 1/(x − b))`` on ``(a, b)``, 0 elsewhere (3.2.1)."""
    x = np.asarray(x, dtype=float)
    inside = (x > a) & (x < b)
    xs = np.where(inside, x, 0.5 * (a + b))
    with np.errstate(over="ignore"):
        f = np.exp(-1.0 / (xs - a) + 1.0 / (xs - b))
    return np.where(inside, f, 0.0)


@functools.lru_cache(maxsize=4)
def _gauss_legendre(nodes: int) -> tuple[Array, Array]:
    return np.polynomial.legendre.leggauss(nodes)  # type: ignore[no-any-return]


def _bump_integral(a: float, b: float, upper: Array, nodes: int = 64) -> Array:
    """``∫_a^upper f`` by Gauss–Legendre on ``[a, upper]`` (f is smooth, flat at ends)."""
    x, w = _gauss_legendre(nodes)
    upper = np.asarray(upper, dtype=float)
    half = 0.5 * (upper - a)
    pts = a + half[..., None] * (x + 1.0)
    return half * np.sum(w * bump(pts, a, b), axis=-1)


def smooth_step_g(s: Array, a: float, b: float) -> Array:
    """``g(s) = ∫_s^b f / ∫_a^b f`` (3.2.2): 1 for ``s ≤ a``, 0 for ``s ≥ b``."""
    s = np.clip(np.asarray(s, dtype=float), a, b)
    total = _bump_integral(a, b, np.asarray(b))
    return 1.0 - _bump_integral(a, b, s) / total


def saturated_distance(d: Array, sensor_range: float) -> Array:
    """``dis = Rs(1 − g(d))`` with ``a = 0``, ``b = Rs`` (3.2.3): ``d`` seen through a sensor."""
    return sensor_range * (1.0 - smooth_step_g(d, 0.0, sensor_range))
