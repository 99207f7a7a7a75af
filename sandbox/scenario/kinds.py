"""Scenario-side models of robot models and controllers, generated from the registries.

The registries :data:`sandbox.core.robots.models.MODELS` and
:data:`sandbox.core.controllers.CONTROLLERS` are the only source of kinds: for every
spec this module derives a pydantic class that adds ``kind: Literal[spec.kind]`` to
the spec's ``params`` (so every parameter keeps its default, bounds and
description), and the discriminated unions :data:`RobotModel` and
:data:`ControllerConfig`.  Registering a new controller therefore adds it to the
scenario format and its JSON Schema with no change here.

Start states use the registry's ``spec.start`` models, subclassed to forbid
non-finite numbers.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field
from pydantic.fields import FieldInfo

from sandbox.core.controllers import CONTROLLERS, ControllerSpec
from sandbox.core.robots.models import MODELS, ModelSpec
from sandbox.scenario.limits import MAX_COORD, Coordinate

__all__ = [
    "CONTROLLER_CLASSES",
    "MODEL_CLASSES",
    "START_CLASSES",
    "ControllerConfig",
    "RobotModel",
    "StartState",
]

#: Added to every registry-derived class: the scenario format is strict (no strings
#: or booleans for numbers; scenario validation turns JSON arrays into tuples first).
_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)

#: Fields of the registry's models that are lengths (m), capped at ``MAX_COORD``.
_LENGTHS = frozenset({"radius", "sensor_range", "wheel_radius", "axle_length"})
#: Fields of the registry's start states that are vectors (m, m/s), bounded per component.
_VECTORS = frozenset({"position", "velocity"})
#: Scalar start fields bounded by ``MAX_COORD`` in magnitude.
_SCALARS = frozenset({"heading", "speed"})


def _camel(kind: str) -> str:
    return "".join(p.capitalize() for p in re.split(r"[^a-zA-Z0-9]+", kind) if p)


def _derive(
    base: type[BaseModel], name: str, doc: str, fields: Mapping[str, tuple[Any, Any]]
) -> type[BaseModel]:
    """A subclass of ``base`` named ``name`` with extra ``fields`` and strict config."""
    namespace: dict[str, Any] = {
        "__module__": __name__,
        "__qualname__": name,
        "__doc__": doc,
        "model_config": _STRICT,
        "__annotations__": {k: t for k, (t, _) in fields.items()},
    }
    namespace.update({k: f for k, (_, f) in fields.items()})
    return type(name, (base,), namespace)


def _coordinate_tuple(annotation: Any) -> Any:
    """``tuple[Coordinate, ...]``, or ``n`` of them where ``annotation`` fixes ``n``."""
    for arg in (annotation, *getattr(annotation, "__args__", ())):
        args = getattr(arg, "__args__", ())
        if getattr(arg, "__origin__", None) is tuple and args and Ellipsis not in args:
            return tuple[tuple(Coordinate for _ in args)]  # type: ignore[misc]
    return tuple[Coordinate, ...]


def _bounded(base: type[BaseModel]) -> dict[str, tuple[Any, Any]]:
    """Overrides of ``base``'s fields that add the scenario format's magnitude limits.

    Lengths get ``le=MAX_COORD``; start vectors get per-component ``|x| ≤ MAX_COORD``;
    heading and speed get ``|x| ≤ MAX_COORD``.  Defaults and descriptions are kept.
    """
    out: dict[str, tuple[Any, Any]] = {}
    for name, info in base.model_fields.items():
        if name in _LENGTHS:
            out[name] = (info.annotation, FieldInfo.merge_field_infos(info, Field(le=MAX_COORD)))
        elif name in _SCALARS:
            bound = Field(ge=-MAX_COORD, le=MAX_COORD)
            out[name] = (info.annotation, FieldInfo.merge_field_infos(info, bound))
        elif name in _VECTORS:
            vector = _coordinate_tuple(info.annotation)
            optional = type(None) in getattr(info.annotation, "__args__", ())
            annotation = (vector | None) if optional else vector
            keep = FieldInfo.merge_field_infos(info)
            keep.annotation, keep.metadata = annotation, list(info.metadata)
            out[name] = (annotation, keep)
    return out


def _model_class(spec: ModelSpec) -> type[BaseModel]:
    dims = "/".join(f"{d}-D" for d in sorted(spec.dims))
    doc = f"{spec.title} ({dims}); robot model kind {spec.kind!r}."
    kind = Field(description=f"Robot model kind: {spec.title}.")
    fields = {"kind": (Literal[spec.kind], kind), **_bounded(spec.params)}
    return _derive(spec.params, f"{_camel(spec.kind)}Model", doc, fields)


def _controller_class(spec: ControllerSpec) -> type[BaseModel]:
    doc = f"{spec.title}, {spec.chapter}. {spec.description}".strip()
    kind = Field(description=f"Controller kind: {spec.title}.")
    return _derive(
        spec.params, f"{_camel(spec.kind)}Controller", doc, {"kind": (Literal[spec.kind], kind)}
    )


def _start_classes() -> Mapping[type[BaseModel], type[BaseModel]]:
    out: dict[type[BaseModel], type[BaseModel]] = {}
    for spec in MODELS.values():
        if spec.start not in out:
            name = f"{spec.start.__name__}State"
            doc = spec.start.__doc__ or f"Start state ({spec.start.__name__})."
            out[spec.start] = _derive(spec.start, name, doc, _bounded(spec.start))
    return MappingProxyType(out)


#: Robot model kind → its scenario class (``kind`` plus ``spec.params``).
MODEL_CLASSES: Mapping[str, type[BaseModel]] = MappingProxyType(
    {kind: _model_class(spec) for kind, spec in MODELS.items()}
)
#: Controller kind → its scenario class (``kind`` plus ``spec.params``).
CONTROLLER_CLASSES: Mapping[str, type[BaseModel]] = MappingProxyType(
    {kind: _controller_class(spec) for kind, spec in CONTROLLERS.items()}
)
_STARTS = _start_classes()
#: Robot model kind → the scenario class of its ``start``.
START_CLASSES: Mapping[str, type[BaseModel]] = MappingProxyType(
    {kind: _STARTS[spec.start] for kind, spec in MODELS.items()}
)

if TYPE_CHECKING:  # static view of the unions generated at run time

    class RobotModel(BaseModel):
        kind: str
        radius: float
        sensor_range: float

    class ControllerConfig(BaseModel):
        kind: str

    class StartState(BaseModel):
        position: tuple[float, ...]

else:
    RobotModel = Annotated[
        Union[tuple(MODEL_CLASSES.values())],  # noqa: UP007 - built at run time
        Field(discriminator="kind", description="The robot model; `kind` selects it."),
    ]
    ControllerConfig = Annotated[
        Union[tuple(CONTROLLER_CLASSES.values())],  # noqa: UP007
        Field(discriminator="kind", description="The controller; every gain is optional."),
    ]
    StartState = Annotated[
        Union[tuple(dict.fromkeys(_STARTS.values()))],  # noqa: UP007
        Field(description="Start state; its fields depend on the model kind."),
    ]
