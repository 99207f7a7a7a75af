"""A condition's declared reads, checked against the controllers it applies to.

A condition (:class:`~sandbox.core.analysis.conditions.base.Condition`) declares
the gains it reads by name (``reads``, e.g. Lemma 2.3.1 (1) reads ``ka`` and
``xi``) and whether it reads the controller's Ch. 2 field (``uses_field``: ``k1``,
``k2``, ``D`` of (2.1.3), (2.1.5) through ``ControllerSpec.field``).  It applies to
the controllers whose spec lists its id (``ControllerSpec.conditions``), or to
every controller when it is a condition of the robot model alone
(``any_controller``); a controller that does not list it is simply not concerned.

:func:`declaration_faults` says what is wrong with one condition against the
registered controllers it applies to; ``register`` raises with these faults, so a
renamed gain fails at import instead of silently hiding a theorem.
:func:`unknown_conditions` says which declared ids no condition answers to (a
renamed or removed condition).  This module knows nothing of the conditions'
registry (:data:`~sandbox.core.analysis.conditions.base.CONDITIONS` imports it).
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping
from functools import cache

from pydantic import BaseModel

from sandbox.core.controllers import CONTROLLERS, ControllerSpec
from sandbox.core.robots.models import MODELS

__all__ = ["declaration_faults", "params_gains", "unknown_conditions"]


@cache
def params_gains(params: type[BaseModel]) -> frozenset[str]:
    """The gains a parameter model has: its fields and its public read-only properties.

    A property is a derived gain, e.g. the formation law's ``xi = 2·zeta·√ka``
    (Lemma 3 of Ch. 6); ``ConditionInputs.gain`` reads it from the parameter object.
    """
    names = set(params.model_fields) | set(params.model_computed_fields)
    for klass in params.__mro__:
        if klass is BaseModel or not issubclass(klass, BaseModel):
            continue
        names.update(
            k for k, v in vars(klass).items() if isinstance(v, property) and not k.startswith("_")
        )
    return frozenset(names)


def _applies_to(
    cid: str, any_controller: bool, controllers: Mapping[str, ControllerSpec]
) -> list[ControllerSpec]:
    return [s for s in controllers.values() if any_controller or cid in s.conditions]


def _field_fault(spec: ControllerSpec) -> str | None:
    """Why the condition cannot read ``spec``'s field, or ``None`` when it can."""
    try:
        fs = spec.field(spec.params())
    except Exception as exc:
        return f"its field cannot be built from its default gains ({type(exc).__name__}: {exc})"
    if fs is None:
        return "it declares no field (the condition would see the §2.4 defaults)"
    if fs.indicative:
        return "its field is drawn for orientation only: its law does not descend it"
    return None


def declaration_faults(
    cid: str,
    reads: Iterable[str],
    *,
    uses_field: bool = False,
    models: Collection[str] | None = None,
    any_controller: bool = False,
    controllers: Mapping[str, ControllerSpec] | None = None,
) -> list[str]:
    """What is wrong with condition ``cid``'s declaration (empty when nothing is).

    For every controller it applies to (``controllers``, default the registry):
    every gain in ``reads`` must be a gain of its params model
    (:func:`params_gains`), and with ``uses_field`` it must descend a field.
    ``models`` must name registered robot models.
    """
    faults: list[str] = []
    if models is not None:
        unknown = sorted(set(models) - set(MODELS))
        if unknown:
            faults.append(f"unknown robot model kinds {unknown} (known: {', '.join(MODELS)})")
    specs = _applies_to(cid, any_controller, CONTROLLERS if controllers is None else controllers)
    for spec in specs:
        gains = params_gains(spec.params)
        missing = [g for g in reads if g not in gains]
        if missing:
            faults.append(
                f"controller {spec.kind!r} ({spec.params.__name__}) has no gain "
                f"{', '.join(repr(g) for g in missing)}; its gains: {', '.join(sorted(gains))}"
            )
        why = _field_fault(spec) if uses_field else None
        if why is not None:
            faults.append(f"it reads the field of controller {spec.kind!r}, but {why}")
    return faults


def unknown_conditions(
    registered: Collection[str], controllers: Mapping[str, ControllerSpec] | None = None
) -> list[str]:
    """One fault per controller that declares a condition id nobody registered."""
    faults = []
    for spec in (CONTROLLERS if controllers is None else controllers).values():
        unknown = [c for c in spec.conditions if c not in registered]
        if unknown:
            faults.append(
                f"controller {spec.kind!r} declares conditions {unknown} that are not "
                "registered (renamed or removed?)"
            )
    return faults
