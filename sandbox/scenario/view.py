"""The scenario document as the checks and the builders read it: :class:`ScenarioView`.

The dependency between the scenario modules is one-way (each imports only
modules of the lines above it)::

    limits            (sizes and number types of the format)
    faults, kinds     (JSON-path faults; the registries' models and controllers)
    viewport          (the optional top-level ``view``: what is shown first)
    parts             (motions, obstacles, targets, robots, sim)
    view              (this protocol)
    build, formation  (to the core's world; the formation block's checks)
    checks            (document and geometric checks)
    models            (Scenario: validates itself with the checks)
    load              (JSON text and files to a Scenario)

:class:`~sandbox.scenario.models.Scenario` validates itself with the checks of
:mod:`sandbox.scenario.checks`, so the checks (and what they call: the builders of
:mod:`sandbox.scenario.build`, the formation checks of :mod:`sandbox.scenario.formation`)
cannot import it.  They read a scenario through this protocol instead, made of
the parts of :mod:`sandbox.scenario.parts`; ``Scenario`` satisfies it (mypy checks
that where ``Scenario`` calls them), and so would any other object with these
read-only attributes.
"""

from __future__ import annotations

from typing import Protocol

from sandbox.core.controllers.formation.params import FormationTeam
from sandbox.scenario.parts import Bounds, Obstacle, Robot, Target

__all__ = ["ScenarioView"]


class ScenarioView(Protocol):
    """What the checks and the builders read of a scenario (all read-only)."""

    @property
    def dimension(self) -> int:
        """2 or 3; every coordinate has this length."""
        ...

    @property
    def bounds(self) -> Bounds:
        """Axis-aligned extent of the scene (m)."""
        ...

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles, ids unique among them."""
        ...

    @property
    def targets(self) -> tuple[Target, ...]:
        """The targets, ids unique among them."""
        ...

    @property
    def robots(self) -> tuple[Robot, ...]:
        """The robots, ids unique among them."""
        ...

    @property
    def formation(self) -> FormationTeam | None:
        """The top-level ``formation`` block (Ch. 6, §6.4), if any."""
        ...
