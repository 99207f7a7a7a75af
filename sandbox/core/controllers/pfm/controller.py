"""The standard potential-field law (2.1.6): ``u1 = −∇Pa − ∇Pr − ξ v``.

Lyapunov function ``V = Pa + Pr + ½‖v‖²`` (Lemma 2.3.3), ``V̇ = −ξ‖v‖² ≤ 0`` for a
static goal.  A trapped robot comes to rest at a local minimum of ``P``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from pydantic import Field

from sandbox.core.compiled import numba_enabled
from sandbox.core.controllers.channels import event
from sandbox.core.controllers.common import (
    POTENTIAL_CHANNELS,
    FieldGains,
    gains_field,
    kinetic,
    standard_field,
)
from sandbox.core.controllers.pfm.compiled import standard_law
from sandbox.core.controllers.registry import ControllerSpec, MonitorRule
from sandbox.core.rows import row_norm
from sandbox.core.types import Array, BoolArray, Command, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = ["SPEC", "PfmParams", "step"]


class PfmParams(FieldGains):
    """Gains of (2.1.6); defaults are the thesis's §2.4 values."""

    #: None: (2.1.6) is memoryless (its memory only flags who is trapped, to report
    #: entries), so every gain takes effect at the next step.
    memory_gains: ClassVar[frozenset[str]] = frozenset()

    sigma: float = Field(
        0.01,
        gt=0,
        le=10,
        description="σ of Definition 7, for reporting only: the robot counts as trapped "
        "when it is in a repelling region with ‖v‖ ≤ σ and ‖u1‖ ≤ σ.",
    )


@dataclass(frozen=True)
class PfmMemory:
    """The law is memoryless; this only remembers who was trapped, to report entries."""

    trapped: BoolArray


def init(state: RobotState, world: WorldView, params: PfmParams) -> PfmMemory:
    return PfmMemory(np.zeros(state.n, dtype=bool))


def step(
    state: RobotState, world: WorldView, t: float, params: PfmParams, memory: PfmMemory
) -> tuple[Command, PfmMemory, Telemetry]:
    """(2.1.6) for a batch (through :mod:`~sandbox.core.controllers.pfm.compiled` with numba)."""
    if numba_enabled():
        pa_v, pr_v, u, V, trapped, entered = standard_law(
            state, world, params.k1, params.k2, params.D, params.xi, params.sigma, memory.trapped
        )
        return Command("accel", u), PfmMemory(trapped), _telemetry(pa_v, pr_v, V, entered)
    pa, pr, p = standard_field(state.position, world.goal, world, params.k1, params.k2, params.D)
    u = -p.gradient - params.xi * state.velocity
    sigma = params.sigma
    speed = row_norm(state.velocity)
    at_rest = (pr.value > 0.0) & (speed <= sigma) & (row_norm(u) <= sigma)  # Def. 7
    # Hysteresis: a trapped robot counts as freed only once it moves at 10σ again.
    trapped = at_rest | (memory.trapped & (speed <= 10.0 * sigma))
    telemetry = _telemetry(pa.value, pr.value, p.value + kinetic(state), trapped & ~memory.trapped)
    return Command("accel", u), PfmMemory(trapped), telemetry


def _telemetry(pa: Array, pr: Array, V: Array, entered: BoolArray) -> Telemetry:
    return Telemetry(
        stage=np.zeros(pa.shape[0], dtype=np.int64),
        stage_names=SPEC.stage_names,
        lyapunov=V,
        scalars={"Pa": pa, "Pr": pr},
        events={"trapped": entered},
    )


SPEC = ControllerSpec(
    kind="pfm",
    title="Standard potential field (2.1.6)",
    chapter="Ch. 2, (2.1.6)",
    params=PfmParams,
    output="accel",
    dims=frozenset({2, 3}),
    stage_names=("standard",),
    init=init,
    step=step,
    description=(
        "u1 = −∇Pa − ∇Pr − ξv: descend the composite potential with damping. "
        "Gets trapped at local minima in front of flat or concave obstacles."
    ),
    field=gains_field,
    lyapunov="V = Pa + Pr + ½‖v‖² (Lemma 2.3.3)",
    monitors=(MonitorRule("lyapunov", "Lemma 2.3.3: V̇ = −ξ‖v‖² ≤ 0"),),
    conditions=("lemma-2.3.1-2", "remark-2.3.2-3", "remark-2.2.1", "sensor-range"),
    channels=(*POTENTIAL_CHANNELS, event("trapped", "trapped (Definition 7)")),
)
