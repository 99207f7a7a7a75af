"""Gains of the switching controller (Ch. 2, §2.3) and the δ bound (2.3.4).

Names are the thesis's symbols in ASCII; defaults are the §2.4 simulation values
(k1 = 1, k2 = 100, D = 1.5 m, ξ = 3.16, ka = 6, γ = 1, σ = 0.01) plus three
sandbox choices documented in :mod:`sandbox.core.controllers.switching.controller`: δ = 1.5,
ε = 0.3 m and direction = ccw.
"""

from __future__ import annotations

import functools
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from sandbox.core.controllers.common import FieldGains

__all__ = [
    "SwitchingParams",
    "delta_bound",
    "q_eigenvalues",
    "vt_floor",
]


class SwitchingParams(FieldGains):
    """Gains of §2.3 named after the thesis's symbols; defaults are §2.4's values."""

    #: The gains the memory of stage B holds: the followed level ``Pr(qp(t_AB))`` and
    #: ``∇Pr`` (k2, D), ``V(t_AB)`` and ``Pa(qp(t_AB))`` of (2.3.5) (k1, k2, D) and the
    #: 3-D tangent ``T`` of (2.3.3) (direction).
    memory_gains: ClassVar[frozenset[str]] = frozenset({"k1", "k2", "D", "direction"})

    xi: float = Field(
        3.16, gt=0, le=100, description="Damping ξ (1/s) in (2.1.6) and (2.3.2); must exceed γ."
    )
    ka: float = Field(
        6.0, gt=0, le=1e3, description="Tracking gain ka of the planned goal in (2.3.2)."
    )
    gamma: float = Field(
        1.0, gt=0, le=100, description="γ of (2.3.3) and of Q in (2.3.4), 0 < γ < ξ."
    )
    sigma: float = Field(
        0.01,
        gt=0,
        le=10,
        description="σ: trapped threshold on ‖v‖ and ‖u1‖ (Def. 7), and the Pa drop that stops qp (2.3.5).",
    )
    delta: float = Field(
        1.5,
        gt=0,
        le=20,
        description="δ of (2.3.3), sets the planned goal's speed (≈0.3 m/s at 1.5). The bound (2.3.4) (≈0.09) is reported as delta_bound.",
    )
    epsilon: float = Field(
        0.3,
        gt=0,
        le=10,
        description="ε (m): half-width of the obstacle-free band around the followed equipotential (2.3.6).",
    )
    direction: Literal["ccw", "cw"] = Field(
        "ccw",
        description="Turning sense of the planned goal: 2-D T = +ẑ (ccw, obstacle on the left) or −ẑ (cw); 3-D flips T.",
    )

    velocity_command: bool = Field(
        False,
        description=(
            "Set for models that realise u1 as a velocity through the (2.5.2) heading adapter "
            "(unicycle, differential_drive): the damping term then uses the commanded velocity, "
            "u1 = F − ξu1, i.e. u1 = F/(1 + ξ) with F = −∇P (A) or −ka(qr − qp) (B)."
        ),
    )

    @model_validator(mode="after")
    def _xi_above_gamma(self) -> SwitchingParams:
        if not self.xi > self.gamma:
            raise ValueError(
                f"xi ({self.xi}) must exceed gamma ({self.gamma}): (2.3.3) needs ξ(·) > γ"
            )
        return self


@functools.lru_cache(maxsize=64)
def q_eigenvalues(params: SwitchingParams) -> tuple[float, float]:
    """``λmin, λmax`` of ``Q = [[1, γ], [γ, ka + γξ]]``, the matrix of ``VT`` (2.3.7)."""
    g = params.gamma
    lam = np.linalg.eigvalsh(np.array([[1.0, g], [g, params.ka + g * params.xi]]))
    return float(lam[0]), float(lam[1])


@functools.lru_cache(maxsize=64)
def delta_bound(params: SwitchingParams, max_speed: float | None) -> float:
    """The right side of (2.3.4): ``sqrt(λmin(Q)/λmax(Q))·min(ε, v̄r)``.

    ``max_speed = None`` (no bound) gives ``min = ε``.
    """
    lo, hi = q_eigenvalues(params)
    vbar = np.inf if max_speed is None else float(max_speed)
    return float(np.sqrt(lo / hi) * min(params.epsilon, vbar))


def vt_floor(params: SwitchingParams | None) -> float:
    """``½λmax(Q)δ²``: below it (2.3.9) lets ``VT`` rise (the ball ``‖z‖ ≤ δ``)."""
    if params is None:
        return -np.inf
    return 0.5 * q_eigenvalues(params)[1] * params.delta * params.delta
