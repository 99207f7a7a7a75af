"""The radial profiles of the repulsive potentials, in the clearance ``d``.

- Log barrier (2.1.5): ``Pr = kr(ln(D/d) − (D − d)/D)`` for ``0 < d < D``, ``0`` for
  ``d ≥ D`` and ``+∞`` for ``d ≤ 0``.
- Khatib's repulsion (Ch. 1): ``Ur = ½η(1/ρ − 1/ρ0)²`` for ``ρ ≤ ρ0``, else 0.

Each returns the value and its first two derivatives with respect to the clearance.
The numpy reference of the compiled barrier kernels
(:mod:`sandbox.core.fields.barrier_compiled`); :mod:`sandbox.core.fields.potentials`
re-exports both and lifts them to space.
"""

from __future__ import annotations

import numpy as np

from sandbox.core.constants import BARRIER_FLOOR
from sandbox.core.types import Array

__all__ = ["khatib_profile", "log_barrier_profile"]

_FLOOR = BARRIER_FLOOR


def log_barrier_profile(
    d: Array, D: float, kr: float, *, second: bool = True
) -> tuple[Array, Array, Array | None]:
    """(2.1.5): ``Pr(d)``, ``dPr/dd = kr(1/D − 1/d)`` and ``d²Pr/dd² = kr/d²``.

    Zero for ``d ≥ D``; value ``+∞`` for ``d ≤ 0`` where the derivatives use the
    floor ``d = 1e-9·D`` so they stay finite.  ``second=False`` skips ``d²Pr/dd²``
    (returned as ``None``).
    """
    d = np.asarray(d, dtype=float)
    active = d < D
    dd = np.maximum(d, _FLOOR * D)  # > 0: log and 1/dd stay finite
    value = np.where(active, kr * (np.log(D / dd) - (D - dd) / D), 0.0)
    value[d <= 0.0] = np.inf
    d1 = np.where(active, kr * (1.0 / D - 1.0 / dd), 0.0)
    d2 = np.where(active, kr / (dd * dd), 0.0) if second else None
    return value, d1, d2


def khatib_profile(d: Array, rho0: float, eta: float) -> tuple[Array, Array, Array]:
    """Khatib's ``Ur = ½η(1/ρ − 1/ρ0)²`` for ``ρ ≤ ρ0`` with derivatives in ``ρ``."""
    d = np.asarray(d, dtype=float)
    active = d < rho0
    dd = np.maximum(d, _FLOOR * rho0)
    w = 1.0 / dd - 1.0 / rho0
    value = np.where(active, 0.5 * eta * w * w, 0.0)
    value = np.where(d <= 0.0, np.inf, value)
    d1 = np.where(active, -eta * w / (dd * dd), 0.0)
    d2 = np.where(active, eta * (1.0 / dd**4 + 2.0 * w / dd**3), 0.0)
    return value, d1, d2
