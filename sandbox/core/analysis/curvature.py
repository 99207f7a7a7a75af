"""Theorem 2.2.1: saddle or local minimum from the curvatures of the level sets.

At a stationary point ``q*`` take the frame with the goal at the origin and ``q*``
on the ``+y`` axis.  When the line ``qg → q*`` is normal to both equipotentials
(``∇Pa ∥ ∇Pr`` at ``q*``), the cross derivatives vanish (2.2.1) and both level
sets are convex at ``q*``, the theorem compares

- ``kaq = (∂²Pa/∂x²)/(∂Pa/∂y)`` (2.2.5), the curvature of ``Ca(Pa(q*))``;
- ``krq = |∂²Pr/∂x²|/|∂Pr/∂y|`` (2.2.7), the curvature of ``Cr(Pr(q*))``;

and ``q*`` is not a local minimum (a saddle) iff ``kaq < krq``; the tangential
eigenvalue of the Jacobian of ``−∇P`` is then ``λ1 = (∂Pa/∂y)(krq − kaq)`` (2.2.9).

Where the theorem applies (checked numerically, relative tolerance ``tol``):

1. ``q* ≠ qg``, ``∂Pa/∂y > 0`` and ``∂Pr/∂y < 0``, and ``∇Pr`` has no component
   across the line (``∇Pa ∥ ∇Pr``; at a converged stationary point this holds up
   to the residual);
2. ``∂²Pr/∂x∂y = 0`` (the Hessian of ``Pr`` does not couple the normal to the
   tangent plane; true for one active obstacle, since ``∇²d·∇d = 0``, usually
   false where two repelling regions overlap);
3. ``Sr`` convex at ``q*``: ``∂²Pr/∂x² ≤ 0`` for every tangent ``x``.  (``Sa`` is
   a sphere, always convex.)  Concave obstacle sides fail this.

**3-D.**  The tangent plane is 2-D and the theorem says "for some T".  Since
``kaq = 2k1/‖∇Pa‖`` is the same for every tangent, the deciding plane is the one
containing the normal and the principal direction of ``Sr`` with the largest
curvature (the eigenvector of the tangent block of ``∇²Pr`` with the most negative
eigenvalue); ``krq`` is reported for that direction, and ``tangent`` names it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from sandbox.core.analysis.stationary.search import StationaryPoint
from sandbox.core.types import Array

__all__ = ["CurvatureTest", "curvature_test", "tangent_basis"]


@dataclass(frozen=True)
class CurvatureTest:
    """Theorem 2.2.1 evaluated at one stationary point.

    Attributes:
        kaq, krq: the curvatures (2.2.5), (2.2.7).
        verdict: ``"saddle"`` if ``kaq < krq`` else ``"local_minimum"``.
        normal: ``(dim,)`` the frame's ``+y`` axis, ``(q* − qg)/‖q* − qg‖``.
        tangent: ``(dim,)`` the frame's ``x`` axis (the deciding principal direction).
        lambda1: ``(∂Pa/∂y)(krq − kaq)``, the theorem's tangential eigenvalue (2.2.9).
    """

    kaq: float
    krq: float
    verdict: Literal["saddle", "local_minimum"]
    normal: Array
    tangent: Array
    lambda1: float


def tangent_basis(normal: Array) -> Array:
    """``(dim, dim−1)`` orthonormal basis of the plane orthogonal to ``normal``.

    2-D: the single column is ``normal`` turned clockwise by 90° (``(n_y, −n_x)``).
    """
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    if n.shape[0] == 2:
        return np.array([[n[1]], [-n[0]]])
    # Gram–Schmidt from the axis least aligned with n, completed by a cross product.
    k = int(np.argmin(np.abs(n)))
    e = np.zeros_like(n)
    e[k] = 1.0
    t1 = e - n * float(n @ e)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    return np.stack([t1, t2], axis=1)


def curvature_test(
    point: StationaryPoint, goal: Array, *, tol: float = 1e-6
) -> CurvatureTest | None:
    """Theorem 2.2.1 at ``point``, or ``None`` where its hypotheses fail."""
    q = np.asarray(point.position, dtype=float)
    g = np.asarray(goal, dtype=float)
    r = q - g
    dist = float(np.linalg.norm(r))
    if dist <= 0.0:
        return None
    y = r / dist
    ga, gr = point.grad_attractive, point.grad_repulsive
    ha, hr = point.hessian_attractive, point.hessian_repulsive
    dpa_dy, dpr_dy = float(ga @ y), float(gr @ y)
    scale_g = max(float(np.linalg.norm(ga)), float(np.linalg.norm(gr)), 1e-300)
    if not (dpa_dy > 0.0 and dpr_dy < 0.0):
        return None
    # 1. the line qg→q* is normal to both level sets.
    if np.linalg.norm(gr - dpr_dy * y) > tol * scale_g or np.linalg.norm(ga - dpa_dy * y) > (
        tol * scale_g
    ):
        return None
    basis = tangent_basis(y)
    scale_h = max(float(np.linalg.norm(hr)), float(np.linalg.norm(ha)), 1e-300)
    # 2. no coupling between the normal and the tangent plane (2.2.1).
    if np.linalg.norm(basis.T @ hr @ y) > tol * scale_h:
        return None
    block_r = basis.T @ hr @ basis
    block_a = basis.T @ ha @ basis
    w, v = np.linalg.eigh(0.5 * (block_r + block_r.T))
    # 3. Sr convex at q*: ∂²Pr/∂x² ≤ 0 in every tangent direction.
    if w[-1] > tol * scale_h:
        return None
    j = 0  # most negative: the largest curvature of Sr
    t = basis @ v[:, j]
    d2pr = min(float(w[j]), 0.0)
    d2pa = float(t @ ha @ t)
    if d2pa <= 0.0 or np.linalg.norm(block_a - d2pa * np.eye(block_a.shape[0])) > tol * scale_h:
        return None
    kaq = d2pa / dpa_dy
    krq = abs(d2pr) / abs(dpr_dy)
    verdict: Literal["saddle", "local_minimum"] = "saddle" if kaq < krq else "local_minimum"
    return CurvatureTest(
        kaq=kaq,
        krq=krq,
        verdict=verdict,
        normal=y,
        tangent=t,
        lambda1=dpa_dy * (krq - kaq),
    )
