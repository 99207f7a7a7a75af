"""Controllers of the thesis behind one registry (:data:`CONTROLLERS`)."""

from __future__ import annotations

from collections.abc import Mapping

from sandbox.core.controllers.formation import controller as formation
from sandbox.core.controllers.pfm import controller as pfm
from sandbox.core.controllers.polar import controller as polar
from sandbox.core.controllers.registry import ControllerSpec
from sandbox.core.controllers.switching import controller as switching
from sandbox.core.controllers.time_varying import controller as time_varying
from sandbox.core.controllers.tracking import controller as tracking

__all__ = ["CONTROLLERS", "ControllerSpec", "get_controller"]

CONTROLLERS: Mapping[str, ControllerSpec] = {
    spec.kind: spec
    for spec in (
        pfm.SPEC,
        switching.SPEC,
        polar.SPEC,
        tracking.SPEC,
        time_varying.SPEC,
        formation.SPEC,
    )
}


def get_controller(kind: str) -> ControllerSpec:
    """The registered controller ``kind``; ``KeyError`` lists the known ones."""
    try:
        return CONTROLLERS[kind]
    except KeyError:
        known = ", ".join(CONTROLLERS)
        raise KeyError(f"unknown controller {kind!r}; known: {known}") from None
