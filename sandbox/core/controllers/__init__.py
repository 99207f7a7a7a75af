"""Controllers of the thesis behind one registry (:data:`CONTROLLERS`)."""

from __future__ import annotations

from collections.abc import Mapping

from sandbox.core.controllers import formation, pfm, polar, switching, time_varying, tracking
from sandbox.core.controllers.registry import ControllerSpec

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
