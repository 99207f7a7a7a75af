"""The controller plug-in contract.

A controller is a frozen pydantic parameter model plus pure functions::

    init(state, world, params) -> memory
    step(state, world, t, params, memory) -> (command, memory, telemetry)

``state`` and ``world`` are batched over ``N`` robots (:mod:`sandbox.core.types`).
``memory`` is the controller's own immutable value (a frozen dataclass of arrays),
threaded through by the caller, so two simulations never share anything.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from sandbox.core.types import Command, CommandKind, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = ["ControllerSpec", "InitFn", "StepFn"]

InitFn = Callable[[RobotState, WorldView, Any], Any]
StepFn = Callable[[RobotState, WorldView, float, Any, Any], tuple[Command, Any, Telemetry]]


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Attributes:
        kind: the scenario's ``controller.kind``.
        title: a human name for menus.
        chapter: where the thesis defines it (``"Ch. 2, (2.1.6)"``).
        params: frozen pydantic model of the gains; field names are the thesis's
            symbols in ASCII, defaults the thesis's simulation values.
        output: the command kind it produces.
        dims: dimensions it supports.
        stage_names: names of its stages, in telemetry order.
        init, step: the pure functions above.
        description: a paragraph for the UI and ``list``.
    """

    kind: str
    title: str
    chapter: str
    params: type[BaseModel]
    output: CommandKind
    dims: frozenset[int]
    stage_names: tuple[str, ...]
    init: InitFn
    step: StepFn
    description: str = ""

    def incompatibility(self, model_kind: str, accepts: frozenset[str], dim: int) -> str | None:
        """Why this controller cannot drive that model, or ``None`` if it can."""
        if dim not in self.dims:
            dims = "/".join(f"{d}-D" for d in sorted(self.dims))
            return f"controller {self.kind!r} works in {dims} only, the scenario is {dim}-D"
        if self.output not in accepts:
            return (
                f"controller {self.kind!r} outputs {self.output} commands, which the "
                f"{model_kind!r} model cannot execute"
            )
        return None
