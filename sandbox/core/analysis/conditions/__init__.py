"""The thesis's theorem conditions, checked on one robot's world (data out, no drawing).

:mod:`~sandbox.core.analysis.conditions.base` holds the registry and the helpers;
the conditions register themselves on import, Ch. 2 first (the registry order is the
order of ``analyze``'s output): :mod:`~sandbox.core.analysis.conditions.ch2` and
:mod:`~sandbox.core.analysis.conditions.ch3_6`.  Registration checks each condition's
declared gains against the controllers that list it
(:mod:`~sandbox.core.analysis.conditions.declared`); once both are imported,
:func:`~sandbox.core.analysis.conditions.base.check_registry` checks that every
condition a controller lists exists.  Either raises ``ValueError`` at import.
"""

from sandbox.core.analysis.conditions import ch2, ch3_6  # noqa: F401  (registration)
from sandbox.core.analysis.conditions.base import (
    ConditionInputs,
    Outcome,
    check_conditions,
    check_registry,
)

check_registry()  # every condition a controller lists is registered

__all__ = ["ConditionInputs", "Outcome", "check_conditions"]
