"""The controller plug-in contract.

A controller is a frozen pydantic parameter model plus pure functions::

    init(state, world, params) -> memory
    step(state, world, t, params, memory) -> (command, memory, telemetry)

``state`` and ``world`` are batched over ``N`` robots (:mod:`sandbox.core.types`).
``memory`` is the controller's own immutable value (a frozen dataclass of arrays),
threaded through by the caller, so two simulations never share anything.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from pydantic import BaseModel

from sandbox.core.controllers.channels import (
    Channel,
    ChannelKind,
    CircleAbout,
    ClearanceRings,
    LevelCurve,
    Links,
    Marker,
    Overlay,
)
from sandbox.core.types import Command, CommandKind, RobotState, Telemetry
from sandbox.core.world import Limits, WorldView

__all__ = [
    "DEFAULT_MONITORS",
    "ControllerSpec",
    "DesignInputs",
    "FieldFn",
    "FieldSpec",
    "GainDesign",
    "InitFn",
    "MonitorRule",
    "StepFn",
    "memory_gains",
    "no_field",
]

InitFn = Callable[[RobotState, WorldView, Any], Any]
StepFn = Callable[[RobotState, WorldView, float, Any, Any], tuple[Command, Any, Telemetry]]


@dataclass(frozen=True)
class FieldSpec:
    """The potential a controller descends, in Ch. 2's form.

    ``P(q) = k1‖q − qg‖² + Σi Pri(q)`` with ``Pa`` of (2.1.3) and the log barrier
    (2.1.5) of gain ``k2`` and range ``D`` on the robot's clearance.  ``sources``
    says which of the controller's gains each came from (``"ka/2"``, ``"kr"``,
    ``"default"`` …), for reports.  ``indicative`` marks a field drawn for
    orientation only: the law does not descend it (Ch. 5 has no potential).
    """

    k1: float
    k2: float
    D: float
    sources: Mapping[str, str] = field(default_factory=dict)
    indicative: bool = False


FieldFn = Callable[[Any], FieldSpec | None]


@dataclass(frozen=True)
class MonitorRule:
    """``quantity`` (``"lyapunov"`` or a telemetry scalar) must not rise in ``stages``.

    ``stages`` of ``None``: every stage.  ``floor(params)``: level below which
    rises are allowed (e.g. ``½λmax(Q)δ²`` for ``VT``).  Checked along a recorded
    run by :mod:`sandbox.core.analysis.lyapunov`.
    """

    quantity: str
    statement: str
    stages: tuple[str, ...] | None = None
    floor: Callable[[Any], float] | None = None


#: For a controller that names no rule of its own.
DEFAULT_MONITORS = (MonitorRule("lyapunov", "the controller's Lyapunov function is nonincreasing"),)


@dataclass(frozen=True)
class DesignInputs:
    """What a gain design may read: the robot model's bounds and the run's speeds."""

    limits: Limits
    target_speed: float = 0.0
    obstacle_speed: float = 0.0


@dataclass(frozen=True)
class GainDesign:
    """A gain choice the thesis gives (e.g. (5.3.22)): ``apply(params, inputs)``.

    ``apply`` returns the parameters with the designed gains (validated by the
    params model, so ``ValueError`` when the design leaves the gains' bounds), or
    ``None`` when the inputs give it nothing to design from (an unbounded model).
    """

    source: str
    apply: Callable[[Any, DesignInputs], Any]


def _references(overlay: Overlay) -> tuple[tuple[str, ChannelKind], ...]:
    """The channels an overlay draws from."""
    if isinstance(overlay, Marker):
        return ((overlay.point, "point"),)
    if isinstance(overlay, CircleAbout):
        return (overlay.center, "point"), (overlay.radius, "ring")
    if isinstance(overlay, Links):
        return ((overlay.segments, "segments"),)
    if isinstance(overlay, LevelCurve):
        return (overlay.contour, "contour"), (overlay.anchor, "point")
    assert isinstance(overlay, ClearanceRings)
    return ()


def memory_gains(params: type[BaseModel]) -> frozenset[str]:
    """The gains of the params model ``params`` held in its law's memory.

    The model declares them as a ``ClassVar`` ``memory_gains``: the gains that a value
    or a decision the memory carries from step to step was computed with (a stored
    level of ``P``, a stage entered under a range, a hysteresis band …).  Changing one
    makes that memory stale, so a running session restarts at ``t = 0`` rather than
    go on under a law its memory never followed; any other gain takes effect at the
    next step.  A model that declares nothing holds every gain in memory (the safe
    reading: a change restarts).
    """
    declared = getattr(params, "memory_gains", None)
    if declared is None:
        return frozenset(params.model_fields)
    return frozenset(declared)


def no_field(params: Any) -> FieldSpec | None:
    """For controllers that descend no potential."""
    return None


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Attributes:
        kind: the scenario's ``controller.kind``.
        title: a human name for menus.
        chapter: where the thesis defines it (``"Ch. 2, (2.1.6)"``).
        params: frozen pydantic model of the gains; field names are the thesis's
            symbols in ASCII, defaults the thesis's simulation values; its
            ``memory_gains`` declares the gains its memory holds (:func:`memory_gains`).
        output: the command kind it produces.
        dims: dimensions it supports.
        stage_names: names of its stages, in telemetry order.
        init, step: the pure functions above.
        description: a paragraph for the UI and ``list``.
        field: ``params -> FieldSpec | None``, the potential the law descends; the
            analyses, basin maps and UI overlays all take it from here.
        lyapunov: the Lyapunov function its telemetry's ``lyapunov`` reports, with
            its equation number, for plots and reports.
        monitors: what must not rise along a run (:class:`MonitorRule`).
        conditions: ids of the thesis's sufficient conditions that are hypotheses of
            its theorems (``"lemma-2.3.1-2"`` …), evaluated by
            :mod:`sandbox.core.analysis.conditions.base`; the analysis, the browser and
            ``analyze`` list exactly these (plus the robot model's own conditions).
        theorem_gains: the thesis's gain design for it, if it gives one; the browser
            offers it as a button.
        needs_peers: the controller reads ``world.peers`` (the other robots).
        per_robot_params: robots of this controller with different gains are still
            batched; ``step`` then receives a tuple of parameter objects, one a member.
        tracked: a scalar channel the UI plots as the tracking error (the distance
            to the target ``tracking_error``, ``rho_rg``; Ch. 6's ``formation_error``),
            or ``None`` for a law that does not track (no such plot).
        channels: every key of its telemetry, with a label, colour and unit
            (:class:`~sandbox.core.controllers.channels.Channel`).
        overlays: what the browser may draw from those channels or the gains
            (:data:`~sandbox.core.controllers.channels.Overlay`); the UI renders each kind
            generically.  Checked against ``channels`` when the spec is made.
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
    field: FieldFn = no_field
    lyapunov: str = "V"
    monitors: tuple[MonitorRule, ...] = DEFAULT_MONITORS
    conditions: tuple[str, ...] = ()
    theorem_gains: GainDesign | None = None
    needs_peers: bool = False
    per_robot_params: bool = False
    tracked: str | None = None
    channels: tuple[Channel, ...] = ()
    overlays: tuple[Overlay, ...] = ()

    def __post_init__(self) -> None:
        names = [(c.kind, c.name) for c in self.channels]
        if len(set(names)) != len(names):
            raise ValueError(f"controller {self.kind!r} declares a channel twice")
        if self.tracked is not None:
            self._need(self.tracked, "scalar")
        if self.channels:  # a spec that declares channels declares what it monitors
            for rule in self.monitors:
                if rule.quantity != "lyapunov":
                    self._need(rule.quantity, "scalar")
        for overlay in self.overlays:
            for name, kind in _references(overlay):
                self._need(name, kind)
        unknown = memory_gains(self.params) - set(self.params.model_fields)
        if unknown:
            raise ValueError(
                f"controller {self.kind!r} declares memory gains it does not have: "
                f"{', '.join(sorted(unknown))}"
            )

    def _need(self, name: str, kind: ChannelKind) -> None:
        if self.channel(name, kind) is None:
            raise ValueError(
                f"controller {self.kind!r} uses the {kind} channel {name!r} but does not "
                "declare it in its channels"
            )

    def channel(self, name: str, kind: ChannelKind | None = None) -> Channel | None:
        """The declared channel ``name`` (of ``kind``, if given), or ``None``."""
        return next((c for c in self.channels if c.name == name and kind in (None, c.kind)), None)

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
