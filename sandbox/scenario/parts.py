"""The pieces of a scenario (format v1): motions, obstacles, targets, robots, sim.

Every model forbids unknown fields and non-finite numbers.  Checks that need the
whole document (coordinate lengths against ``dimension``, ids, references, robots
inside obstacles) live in :mod:`sandbox.scenario.checks`; the checks here are
local to one object (a polygon is simple, samples are increasing, …).

Coordinates are tuples; their lengths are checked against the scenario's
``dimension`` by the document checks (2-D shapes have 2, 3-D shapes 3).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Annotated, Any, Literal

import shapely
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ModelWrapValidatorHandler,
    ValidationError,
    ValidationInfo,
    model_validator,
)

from sandbox.core.controllers import CONTROLLERS, ControllerSpec
from sandbox.core.robots.models import MODELS, ModelParams, ModelSpec
from sandbox.scenario.faults import Fault, faults_from_errors, raise_faults
from sandbox.scenario.kinds import START_CLASSES, ControllerConfig, RobotModel, StartState
from sandbox.scenario.limits import (
    MAX_COORD,
    MAX_MOTION_POINTS,
    MAX_POLYGON_VERTICES,
    Coord,
    Coord2,
    Coord3,
    Id,
    PositiveLength,
)

__all__ = [
    "MAX_STEPS",
    "SHAPE_DIMS",
    "SKIP_POLYGON_CHECKS",
    "Bounds",
    "BoxObstacle",
    "CircleObstacle",
    "ConstantVelocityMotion",
    "Motion",
    "Obstacle",
    "PolygonObstacle",
    "RectangleObstacle",
    "Robot",
    "SamplesMotion",
    "Sim",
    "SineMotion",
    "SphereObstacle",
    "StaticMotion",
    "Target",
    "WaypointsMotion",
]

#: Longest simulation a scenario may ask for, in steps (``duration / dt``).
MAX_STEPS = 10**7
#: Validation context key: skip the (super-linear) polygon simplicity checks.
SKIP_POLYGON_CHECKS = "skip_polygon_checks"

#: Strict: a string or boolean is never a number.  Scenario validation turns JSON
#: arrays into tuples first (strict tuples accept only tuples).
_CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True, strict=True)


class _Model(BaseModel):
    model_config = _CONFIG


# --------------------------------------------------------------------------- motions


class StaticMotion(_Model):
    """Does not move (the default)."""

    kind: Literal["static"] = Field(description="Motion kind.")


class ConstantVelocityMotion(_Model):
    """``p(t) = p0 + v·t``."""

    kind: Literal["constant_velocity"] = Field(description="Motion kind.")
    velocity: Coord = Field(description="Velocity v (m/s), `dimension` numbers.")


class WaypointsMotion(_Model):
    """Constant-speed travel ``p0 → points[0] → points[1] …``; ``loop`` closes back to p0."""

    kind: Literal["waypoints"] = Field(description="Motion kind.")
    points: tuple[Coord, ...] = Field(
        min_length=1, max_length=MAX_MOTION_POINTS, description="Waypoints (m), in order."
    )
    speed: float = Field(ge=0, le=MAX_COORD, description="Travel speed (m/s).")
    loop: bool = Field(default=False, description="Return to p0 and repeat; else stop at the end.")


class SineMotion(_Model):
    """Eq. (5.4.1): ``p0 + s·û + A·sin(κ·s)·n̂``, ``s = speed·t``, ``n̂`` û's clockwise normal."""

    kind: Literal["sine"] = Field(description="Motion kind.")
    direction: Coord = Field(description="Direction of travel û (any non-zero length).")
    speed: float = Field(
        default=0.09, ge=0, le=MAX_COORD, description="Speed s' along û (m/s); thesis 0.09."
    )
    amplitude: float = Field(
        default=1.0, ge=-MAX_COORD, le=MAX_COORD, description="Amplitude A (m); thesis 1.0."
    )
    wavenumber: float = Field(
        default=0.15, ge=0, le=MAX_COORD, description="Wavenumber κ (rad/m); thesis 0.15."
    )

    @model_validator(mode="after")
    def _direction_nonzero(self) -> SineMotion:
        if not any(self.direction):
            raise_faults([Fault(("direction",), "must be a non-zero vector")], "SineMotion")
        return self


class SamplesMotion(_Model):
    """Absolute positions at increasing times, linear in between, held outside the range."""

    kind: Literal["samples"] = Field(description="Motion kind.")
    times: tuple[float, ...] = Field(
        min_length=1, max_length=MAX_MOTION_POINTS, description="Sample times (s), increasing."
    )
    points: tuple[Coord, ...] = Field(
        min_length=1, max_length=MAX_MOTION_POINTS, description="Positions (m), one per time."
    )

    @model_validator(mode="after")
    def _consistent(self) -> SamplesMotion:
        faults: list[Fault] = []
        if len(self.points) != len(self.times):
            faults.append(
                Fault(
                    ("points",),
                    f"expected {len(self.times)} points (one per time), got {len(self.points)}",
                )
            )
        for i in range(1, len(self.times)):
            if not self.times[i] > self.times[i - 1]:
                faults.append(Fault(("times", i), "times must be strictly increasing"))
                break
        raise_faults(faults, "SamplesMotion")
        return self


Motion = Annotated[
    StaticMotion | ConstantVelocityMotion | WaypointsMotion | SineMotion | SamplesMotion,
    Field(discriminator="kind", description="Prescribed motion relative to the t = 0 position."),
]


def _static() -> StaticMotion:
    return StaticMotion(kind="static")


_MOTION = Field(
    default_factory=_static,
    description=(
        "How the object moves; it moves its centre (a polygon: its area centroid), "
        "which is at the given position at t = 0. Default: static."
    ),
)

# ------------------------------------------------------------------------- obstacles


class _Obstacle(_Model):
    id: Id


class CircleObstacle(_Obstacle):
    """A disc (2-D)."""

    shape: Literal["circle"] = Field(description="Obstacle shape.")
    center: Coord2 = Field(description="Centre (m) at t = 0.")
    radius: PositiveLength = Field(description="Radius (m), > 0.")
    motion: Motion = _MOTION


class RectangleObstacle(_Obstacle):
    """A rectangle (2-D) turned by ``angle`` about its centre."""

    shape: Literal["rectangle"] = Field(description="Obstacle shape.")
    center: Coord2 = Field(description="Centre (m) at t = 0.")
    size: tuple[PositiveLength, ...] = Field(
        min_length=2,
        max_length=2,
        description="(width along x, height along y) (m) before rotation.",
    )
    angle: float = Field(
        default=0.0,
        ge=-MAX_COORD,
        le=MAX_COORD,
        description="Counter-clockwise rotation about the centre (rad).",
    )
    motion: Motion = _MOTION


class PolygonObstacle(_Obstacle):
    """A simple polygon (2-D), convex or concave, either orientation."""

    shape: Literal["polygon"] = Field(description="Obstacle shape.")
    vertices: tuple[Coord2, ...] = Field(
        min_length=3,
        max_length=MAX_POLYGON_VERTICES,
        description="Vertices (m) at t = 0, in order; not self-intersecting.",
    )
    rf: float = Field(
        default=0.0,
        ge=0,
        le=MAX_COORD,
        description="Rounding radius rf (m) of concave corners (Definition 14); 0: sharp.",
    )
    motion: Motion = _MOTION

    @model_validator(mode="after")
    def _simple(self, info: ValidationInfo) -> PolygonObstacle:
        context = info.context if isinstance(info.context, Mapping) else {}
        if context.get(SKIP_POLYGON_CHECKS):
            return self  # too many vertices in all: the scenario is refused anyway
        poly = shapely.Polygon(self.vertices)
        if not poly.is_valid:
            reason = shapely.is_valid_reason(poly)
            raise_faults([Fault(("vertices",), f"polygon is not simple ({reason})")], "Polygon")
        if poly.area <= 0.0:
            raise_faults([Fault(("vertices",), "polygon has zero area")], "Polygon")
        return self


class SphereObstacle(_Obstacle):
    """A ball (3-D)."""

    shape: Literal["sphere"] = Field(description="Obstacle shape.")
    center: Coord3 = Field(description="Centre (m) at t = 0.")
    radius: PositiveLength = Field(description="Radius (m), > 0.")
    motion: Motion = _MOTION


class BoxObstacle(_Obstacle):
    """An axis-aligned box (3-D)."""

    shape: Literal["box"] = Field(description="Obstacle shape.")
    center: Coord3 = Field(description="Centre (m) at t = 0.")
    size: tuple[PositiveLength, ...] = Field(
        min_length=3, max_length=3, description="Edge lengths along x, y, z (m)."
    )
    motion: Motion = _MOTION


Obstacle = Annotated[
    CircleObstacle | RectangleObstacle | PolygonObstacle | SphereObstacle | BoxObstacle,
    Field(discriminator="shape", description="An obstacle; `shape` selects the kind."),
]

#: Shape name → the dimension it lives in.
SHAPE_DIMS: Mapping[str, int] = {
    "circle": 2,
    "rectangle": 2,
    "polygon": 2,
    "sphere": 3,
    "box": 3,
}

# ------------------------------------------------------------------ targets, bounds


class Target(_Model):
    """A goal point, possibly moving (e.g. a virtual leader)."""

    id: Id
    position: Coord = Field(description="Position (m) at t = 0.")
    motion: Motion = _MOTION


class Bounds(_Model):
    """The axis-aligned extent of the scene (for drawing and sampling)."""

    min: Coord = Field(description="Lower corner (m).")
    max: Coord = Field(description="Upper corner (m), > min on every axis.")


class Sim(_Model):
    """Simulation settings."""

    dt: float = Field(default=0.01, gt=0, description="Time step (s).")
    duration: float = Field(default=300.0, gt=0, description="Simulated time (s).")
    goal_tolerance: float = Field(
        default=0.1,
        gt=0,
        le=MAX_COORD,
        description="A robot within this distance of its target has reached it (m).",
    )
    dwell_time: float | None = Field(
        default=None,
        ge=0,
        le=MAX_COORD,
        description=(
            "How long (s) a robot must stay within goal_tolerance of its target, after "
            "entering it after the start, to have reached it; time_to_goal is when that "
            "stay began and a robot that starts within tolerance must leave first. "
            "null: 2 s for a moving target, 0 for a static one (0: the first instant "
            "within tolerance counts, the start included)."
        ),
    )
    seed: int = Field(
        default=0, ge=0, le=2**63 - 1, description="Random seed (for anything random, e.g. noise)."
    )

    @model_validator(mode="after")
    def _steps(self) -> Sim:
        steps = self.duration / self.dt
        if steps > MAX_STEPS:
            message = f"duration/dt is {steps:.3g} steps; at most {MAX_STEPS:.0e} are allowed"
            raise_faults([Fault(("duration",), message)], "Sim")
        return self


# -------------------------------------------------------------------------- robots


class Robot(_Model):
    """One robot: its model, start state, target and controller."""

    id: Id
    model: RobotModel
    start: StartState
    target: Id = Field(description="Id of the target this robot goes to (`targets[].id`).")
    controller: ControllerConfig

    @model_validator(mode="wrap")
    @classmethod
    def _typed_start(cls, data: Any, handler: ModelWrapValidatorHandler[Robot]) -> Robot:
        """Validate ``start`` against the start model of ``model.kind``."""
        faults: list[Fault] = []
        kind = start_cls = None
        if isinstance(data, Mapping):
            model = data.get("model")
            kind = model.get("kind") if isinstance(model, Mapping) else getattr(model, "kind", None)
            start_cls = START_CLASSES.get(kind) if isinstance(kind, str) else None
            start = data.get("start")
            if start_cls is not None and "start" in data and not isinstance(start, start_cls):
                try:
                    data = {**data, "start": start_cls.model_validate(start)}
                except ValidationError as exc:
                    faults = [
                        Fault(("start", *f.loc), f.message)
                        for f in faults_from_errors(exc.errors(), start)
                    ]
            start = data.get("start")
            speed = start.get("speed") if isinstance(start, Mapping) else getattr(start, "speed", 1)
            if kind == "dynamic_unicycle" and speed == 0 and not isinstance(speed, bool):
                faults.append(Fault(("start", "speed"), _DYN_SPEED))
        try:
            robot = handler(data)
        except ValidationError as exc:
            rest = faults_from_errors(exc.errors(), data)
            if faults or start_cls is None:
                rest = [f for f in rest if f.loc[:1] != ("start",)]
            raise_faults(faults + rest, "Robot")
            raise
        if not isinstance(robot.start, START_CLASSES[robot.model.kind]):
            faults.append(Fault(("start",), f"not a start state of a {robot.model.kind} model"))
        faults.extend(_start_speed_faults(robot))
        raise_faults(faults, "Robot")
        return robot

    @property
    def model_spec(self) -> ModelSpec:
        """The registry entry of this robot's model."""
        return MODELS[self.model.kind]

    @property
    def controller_spec(self) -> ControllerSpec:
        """The registry entry of this robot's controller."""
        return CONTROLLERS[self.controller.kind]

    def model_params(self) -> ModelParams:
        """The model parameters as an instance of the registry's ``spec.params``."""
        return self.model_spec.params.model_validate(self.model.model_dump(exclude={"kind"}))

    def start_state(self) -> BaseModel:
        """The start state as an instance of the registry's ``spec.start``."""
        return self.model_spec.start.model_validate(self.start.model_dump())

    def controller_params(self) -> BaseModel:
        """The gains as an instance of the controller registry's ``spec.params``."""
        data = self.controller.model_dump(exclude={"kind"})
        return self.controller_spec.params.model_validate(data)

    @property
    def radius(self) -> float:
        """Robot radius R (m)."""
        return float(self.model.radius)

    @property
    def position(self) -> tuple[float, ...]:
        """Start position (m)."""
        return tuple(self.start.position)


_DYN_SPEED = "must be non-zero for a dynamic_unicycle: its compensator (4.4.2) divides by the speed"


def _start_speed_faults(robot: Robot) -> list[Fault]:
    """A start speed above the model's ``max_speed`` (the engine would clip it at once)."""
    bound = getattr(robot.model, "max_speed", None)
    if bound is None:
        return []
    velocity = getattr(robot.start, "velocity", None)
    if velocity is not None:
        loc: tuple[str, ...] = ("start", "velocity")
        speed = math.hypot(*velocity)
    elif isinstance(getattr(robot.start, "speed", None), float | int):
        loc = ("start", "speed")
        speed = abs(float(robot.start.speed))  # type: ignore[attr-defined]
    else:
        return []
    if speed <= bound:
        return []
    message = f"start speed {speed:.6g} m/s is above the model's max_speed {bound:g} m/s"
    return [Fault(loc, message)]
