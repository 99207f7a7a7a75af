"""The Newton step of the stationary-point search (:mod:`sandbox.core.analysis.stationary.search`).

:func:`hessians` gives ``∇²P = ∇²Pa + ∇²Pr`` (2.1.3), (2.1.5) with the chain rule
``∇²Pr = Σi Pri''(di)∇di∇diᵀ + Pri'(di)∇²di`` exactly as
:meth:`~sandbox.core.analysis.field.PotentialField.sample` computes it (the same
numpy products, so the same bits), without the values and gradients the search
takes from :meth:`~sandbox.core.analysis.field.PotentialField.values`;
:func:`newton_step` is the eigenvalue-floored step ``Δ = −H⁻¹∇P`` (module doc of
the search, step 2).
"""

from __future__ import annotations

import math

import numpy as np

from sandbox.core.analysis.field import PotentialField
from sandbox.core.compiled import kernel, numba_enabled
from sandbox.core.fields.barrier_compiled import barrier_derivatives
from sandbox.core.types import Array

__all__ = ["hessians", "newton_step"]


def newton_step(grad: Array, hess: Array, floor: float, cap: float) -> Array:
    """``−H⁻¹∇P`` with the eigenvalues floored in magnitude at ``floor``, capped at ``cap``.

    ``np.linalg.eigh`` on both paths; in 2-D the rest is one compiled loop when numba
    is available.  Each of its sums has two terms, so one rounding whatever the order
    (only the sign of a zero component may differ, which adding the step to ``q``
    erases): the same steps as the numpy code, which stays the reference.
    """
    w, v = np.linalg.eigh(hess)
    if grad.shape[1] == 2 and numba_enabled():
        step = np.empty_like(grad)
        _step_2d(w, v, grad, floor, cap, step)
        return step
    w = np.where(np.abs(w) < floor, np.where(w < 0.0, -floor, floor), w)
    coef = np.einsum("nji,nj->ni", v, grad) / w
    step = -np.einsum("nij,nj->ni", v, coef)
    norm = np.linalg.norm(step, axis=1, keepdims=True)
    return step * np.minimum(1.0, cap / np.maximum(norm, 1e-300))  # type: ignore[no-any-return]


@kernel
def _step_2d(w, v, grad, floor, cap, step):  # type: ignore[no-untyped-def]
    """:func:`newton_step` after ``eigh`` in 2-D, into ``step``."""
    for n in range(grad.shape[0]):
        w0, w1 = w[n, 0], w[n, 1]
        if abs(w0) < floor:
            w0 = -floor if w0 < 0.0 else floor
        if abs(w1) < floor:
            w1 = -floor if w1 < 0.0 else floor
        c0 = (v[n, 0, 0] * grad[n, 0] + v[n, 1, 0] * grad[n, 1]) / w0
        c1 = (v[n, 0, 1] * grad[n, 0] + v[n, 1, 1] * grad[n, 1]) / w1
        s0 = -(v[n, 0, 0] * c0 + v[n, 0, 1] * c1)
        s1 = -(v[n, 1, 0] * c0 + v[n, 1, 1] * c1)
        norm = math.sqrt(s0 * s0 + s1 * s1)
        f = min(1.0, cap / max(norm, 1e-300))
        step[n, 0] = s0 * f
        step[n, 1] = s1 * f


def hessians(field: PotentialField, q: Array) -> Array:
    """``∇²P`` ``(N, dim, dim)`` at ``q``, in the field's bounded :meth:`~PotentialField.parts`.

    The same numbers as ``field.sample(q, hessian=True).total.hessian``: the barrier's
    derivatives as :func:`~sandbox.core.fields.potentials.log_barrier_profile` (by
    :func:`~sandbox.core.fields.barrier_compiled.barrier_derivatives`), the two ``matmul`` of
    :func:`~sandbox.core.fields.potentials.repulsive` on the same operands, and ``2k1·I``
    added last (:func:`~sandbox.core.fields.potentials.composite`; addition commutes).
    """
    parts = field.parts(q)
    if len(parts) == 1 and parts[0][1] is field:
        return _block(field, q)
    n, dim = q.shape
    hess = np.empty((n, dim, dim))
    for rows, sub, _ in parts:
        hess[rows] = _block(sub, q[rows])
    return hess


def _block(field: PotentialField, q: Array) -> Array:
    dist = field.distances(q, hessian=True)
    d1, d2 = barrier_derivatives(dist.value, field.D, field.k2)
    n, m, dim = dist.normal.shape
    nn = np.matmul((d2[:, :, None] * dist.normal).transpose(0, 2, 1), dist.normal)
    if dist.hessian is not None:
        flat = dist.hessian.reshape(n, m, dim * dim)
        nn = nn + np.matmul(d1[:, None, :], flat).reshape(n, dim, dim)
    nn += 2.0 * field.k1 * np.eye(dim)
    return nn  # type: ignore[no-any-return]
