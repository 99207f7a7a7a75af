"""Pieces several controllers share: the standard field and Lyapunov function."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict
from pydantic import Field as Gain

from sandbox.core.controllers.channels import Channel, scalar
from sandbox.core.controllers.registry import FieldSpec
from sandbox.core.fields.potentials import Field, attractive, composite, repulsive
from sandbox.core.rows import clip_norm, row_dot
from sandbox.core.types import Array, RobotState
from sandbox.core.world import WorldView

__all__ = [
    "POTENTIAL_CHANNELS",
    "FieldGains",
    "clip_norm",
    "default_field",
    "gains_field",
    "kinetic",
    "standard_field",
]


#: The telemetry scalars ``Pa`` and ``Pr`` at the robot, which several laws report.
POTENTIAL_CHANNELS: tuple[Channel, ...] = (
    scalar("Pa", "attractive potential Pa at the robot"),
    scalar("Pr", "repulsive potential Pr at the robot"),
)


class FieldGains(BaseModel):
    """The gains of the standard field and law (2.1.3), (2.1.5), (2.1.6); §2.4 defaults."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    k1: float = Gain(
        1.0, gt=0, le=100, description="Attractive gain k1 in Pa = k1‖q − qg‖² (2.1.3)."
    )
    k2: float = Gain(
        100.0, gt=0, le=1e4, description="Repulsive gain k2 of the log barrier (2.1.5)."
    )
    D: float = Gain(1.5, gt=0, le=1e4, description="Repelling range Di (m): Pr = 0 beyond it.")
    xi: float = Gain(3.16, gt=0, le=100, description="Damping ξ (1/s) in u1 = −∇P − ξv (2.1.6).")


def gains_field(params: FieldGains) -> FieldSpec:
    """The field of (2.1.3) + (2.1.5) that ``k1``, ``k2``, ``D`` define."""
    return FieldSpec(params.k1, params.k2, params.D, {"k1": "k1", "k2": "k2", "D": "D"})


def default_field(D: float, source: str) -> FieldSpec:
    """An indicative field: §2.4's ``k1``, ``k2`` (the :class:`FieldGains` defaults), range ``D``."""
    fields = FieldGains.model_fields
    return FieldSpec(
        float(fields["k1"].default),
        float(fields["k2"].default),
        D,
        {"k1": "default", "k2": "default", "D": source},
        indicative=True,
    )


def standard_field(
    q: Array, goal: Array, world: WorldView, k1: float, k2: float, D: float
) -> tuple[Field, Field, Field]:
    """``Pa = k1‖q − qg‖²`` (2.1.3), ``Pr`` (2.1.5) with gain ``k2`` and range ``D``.

    Returns ``(Pa, Pr, P)`` at the points ``q`` ``(N, dim)`` for the robot's radius.
    """
    pa = attractive(q, goal, k1)
    pr = repulsive(world.clearance(q, cutoff=D), D, k2)
    return pa, pr, composite(pa, pr)


def kinetic(state: RobotState) -> Array:
    """``½‖v‖²`` per robot."""
    return 0.5 * row_dot(state.velocity, state.velocity)
