"""The scenario file, format version 1 (the public format; see the README and ``schema``).

:class:`Scenario` is the whole document.  Validating one (``Scenario.model_validate``
or :func:`sandbox.scenario.parse_scenario`) reports *every* fault at once, each at
its JSON path: structural faults from pydantic, document-wide faults from
:func:`~sandbox.scenario.checks.check_document` and, once the structure is sound,
geometric faults from :func:`~sandbox.scenario.checks.check_scenario`.  The checks
read the scenario through :class:`~sandbox.scenario.view.ScenarioView` and never
import this module (the layering is in :mod:`sandbox.scenario.view`).

Robot model and controller kinds come from the registries
(:mod:`sandbox.scenario.kinds`).  The parts are defined in
:mod:`sandbox.scenario.parts` and re-exported here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal, TypeVar

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ModelWrapValidatorHandler,
    ValidationError,
    model_validator,
)
from pydantic_core.core_schema import ValidationInfo

from sandbox.core.controllers.formation.params import FormationTeam
from sandbox.scenario.checks import TOO_MANY_VERTICES, as_tuples, check_document, check_scenario
from sandbox.scenario.faults import (
    Fault,
    document_order,
    faults_from_errors,
    merge_faults,
    raise_faults,
)
from sandbox.scenario.kinds import ControllerConfig, RobotModel, StartState
from sandbox.scenario.limits import (
    MAX_DESCRIPTION_LENGTH,
    MAX_ID_LENGTH,
    MAX_OBSTACLES,
    MAX_ROBOTS,
    MAX_TARGETS,
    MAX_TITLE_LENGTH,
)
from sandbox.scenario.parts import (
    MAX_STEPS,
    SHAPE_DIMS,
    SKIP_POLYGON_CHECKS,
    Bounds,
    BoxObstacle,
    CircleObstacle,
    ConstantVelocityMotion,
    Motion,
    Obstacle,
    PolygonObstacle,
    RectangleObstacle,
    Robot,
    SamplesMotion,
    Sim,
    SineMotion,
    SphereObstacle,
    StaticMotion,
    Target,
    WaypointsMotion,
)
from sandbox.scenario.viewport import View

__all__ = [
    "FAULTS",
    "FORMAT_VERSION",
    "MAX_STEPS",
    "SHAPE_DIMS",
    "Bounds",
    "BoxObstacle",
    "CircleObstacle",
    "ConstantVelocityMotion",
    "ControllerConfig",
    "Motion",
    "Obstacle",
    "PolygonObstacle",
    "RectangleObstacle",
    "Robot",
    "RobotModel",
    "SamplesMotion",
    "Scenario",
    "Sim",
    "SineMotion",
    "SphereObstacle",
    "StartState",
    "StaticMotion",
    "Target",
    "View",
    "WaypointsMotion",
]

#: The scenario format version this module reads.
FORMAT_VERSION = 1
#: Validation context key under which :class:`Scenario` leaves its faults.
FAULTS = "faults"


_T = TypeVar("_T")


def _guarded(check: Callable[[_T], list[Fault]], arg: _T) -> list[Fault]:
    """Run a check; an unexpected exception becomes a fault instead of escaping.

    Typed, so mypy checks that a :class:`Scenario` is the
    :class:`~sandbox.scenario.view.ScenarioView` that :func:`check_scenario` reads.
    """
    try:
        faults = check(arg)
    except Exception as exc:
        return [Fault((), f"internal error while validating: {type(exc).__name__}: {exc}")]
    return faults


def _fail(faults: list[Fault], info: ValidationInfo) -> None:
    """Raise ``faults`` (no-op when empty).

    With a dict validation context (as :func:`~sandbox.scenario.validate_scenario`
    passes) the faults are left there under :data:`FAULTS` and the error raised
    holds only the first: converting thousands of faults to pydantic errors and
    back costs more than finding them.
    """
    if not faults:
        return
    if isinstance(info.context, dict):
        info.context[FAULTS] = faults
        raise_faults(faults[:1], "Scenario")
    raise_faults(faults, "Scenario")


def _default_sim() -> Sim:
    return Sim()


class Scenario(BaseModel):
    """A scenario: the world (bounds, obstacles, targets), the robots and the run."""

    model_config = ConfigDict(
        extra="forbid",
        allow_inf_nan=False,
        frozen=True,
        populate_by_name=True,
        strict=True,
        title="Scenario",
    )

    schema_uri: str | None = Field(
        default=None,
        alias="$schema",
        description="Optional URI of this format's JSON Schema, for editors; ignored.",
    )
    version: Literal[1] = Field(description="Format version; must be 1.")
    name: str = Field(
        min_length=1,
        max_length=MAX_ID_LENGTH,
        pattern=r"^[a-z0-9_-]+$",
        description=f"Short id, [a-z0-9_-]+, at most {MAX_ID_LENGTH} characters.",
    )
    title: str | None = Field(
        default=None, max_length=MAX_TITLE_LENGTH, description="Human title, for the UI."
    )
    description: str | None = Field(
        default=None, max_length=MAX_DESCRIPTION_LENGTH, description="Markdown text, for the UI."
    )
    dimension: Literal[2, 3] = Field(description="2 or 3; every coordinate has this length.")
    bounds: Bounds = Field(description="Axis-aligned extent of the scene (m).")
    obstacles: tuple[Obstacle, ...] = Field(
        default=(),
        max_length=MAX_OBSTACLES,
        description=f"Obstacles (at most {MAX_OBSTACLES}); ids unique among them.",
    )
    targets: tuple[Target, ...] = Field(
        default=(),
        max_length=MAX_TARGETS,
        description=f"Targets (at most {MAX_TARGETS}); ids unique among them.",
    )
    robots: tuple[Robot, ...] = Field(
        default=(),
        max_length=MAX_ROBOTS,
        description=f"Robots (at most {MAX_ROBOTS}); ids unique among them.",
    )
    sim: Sim = Field(default_factory=_default_sim, description="Simulation settings.")
    formation: FormationTeam | None = Field(
        default=None,
        description="Optional (Ch. 6): a team of robots running the formation controller "
        "behind a leader target, with slot offsets in the leader's frame and the "
        "communication schedule S(t).",
    )
    view: View | None = Field(
        default=None,
        description="Optional: what the browser and the thumbnails show when the scenario "
        "opens, {center, width}; absent, the view is framed on the robots, the obstacles "
        "and the targets' paths. Changes nothing of a run.",
    )

    @model_validator(mode="wrap")  # type: ignore[arg-type]  # pydantic's stub: ValidationInfo
    @classmethod
    def _check(
        cls, data: Any, handler: ModelWrapValidatorHandler[Scenario], info: ValidationInfo
    ) -> Scenario:
        document = _guarded(check_document, data)
        if isinstance(info.context, dict) and any(
            f.message.startswith(TOO_MANY_VERTICES) for f in document
        ):
            info.context[SKIP_POLYGON_CHECKS] = True
        data = as_tuples(data)
        try:
            scenario = handler(data)
        except ValidationError as exc:
            structural = faults_from_errors(exc.errors(), data)
            _fail(document_order(merge_faults(document, structural), data), info)
            raise
        _fail(document_order(document, data), info)
        _fail(_guarded(check_scenario, scenario), info)
        return scenario

    def target(self, target_id: str) -> Target:
        """The target with id ``target_id`` (``KeyError`` if none)."""
        for t in self.targets:
            if t.id == target_id:
                return t
        raise KeyError(f"no target {target_id!r}")

    def robot(self, robot_id: str) -> Robot:
        """The robot with id ``robot_id`` (``KeyError`` if none)."""
        for r in self.robots:
            if r.id == robot_id:
                return r
        raise KeyError(f"no robot {robot_id!r}")

    def to_json_data(self) -> dict[str, Any]:
        """The scenario as JSON-ready data that parses back to an equal scenario."""
        data: dict[str, Any] = self.model_dump(mode="json", by_alias=True)
        for key in ("$schema", "title", "description", "formation", "view"):
            if data.get(key) is None:
                data.pop(key, None)
        return data
