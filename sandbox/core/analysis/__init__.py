"""Stability analysis of the thesis's fields and laws: data out, no drawing.

- :mod:`~sandbox.core.analysis.field`: the composite potential one robot sees, and
  :func:`field_gains`, the one rule for which controller gains define it.
- :mod:`~sandbox.core.analysis.stationary.search`: stationary points (Definition 4);
  kink minima in :mod:`~sandbox.core.analysis.stationary.kinks`, seeds in
  :mod:`~sandbox.core.analysis.stationary.seeds`.
- :mod:`~sandbox.core.analysis.curvature`: Theorem 2.2.1's curvature test.
- :mod:`~sandbox.core.analysis.attraction`: Pc and the region M of Lemma 2.3.3.
- :mod:`~sandbox.core.analysis.conditions.base`: the theorem-condition registry; the
  conditions in :mod:`~sandbox.core.analysis.conditions.ch2` and
  :mod:`~sandbox.core.analysis.conditions.ch3_6`.
- :mod:`~sandbox.core.analysis.lyapunov`: monitors of V along a trace.

Basin maps (simulation) live in :mod:`sandbox.sim.batch`.
"""

from sandbox.core.analysis.attraction import (
    RegionOfAttraction,
    attraction_obstruction,
    centripetal_threshold,
    region_of_attraction,
)
from sandbox.core.analysis.conditions.base import (
    CONDITIONS,
    Condition,
    ConditionInputs,
    ConditionResult,
    check_conditions,
    register,
)
from sandbox.core.analysis.curvature import CurvatureTest, curvature_test
from sandbox.core.analysis.field import PotentialField, field_gains
from sandbox.core.analysis.lyapunov import Increase, find_increases, monitor_history
from sandbox.core.analysis.stationary.search import (
    StationaryPoint,
    StationarySearch,
    find_stationary_points,
)

__all__ = [
    "CONDITIONS",
    "Condition",
    "ConditionInputs",
    "ConditionResult",
    "CurvatureTest",
    "Increase",
    "PotentialField",
    "RegionOfAttraction",
    "StationaryPoint",
    "StationarySearch",
    "attraction_obstruction",
    "centripetal_threshold",
    "check_conditions",
    "curvature_test",
    "field_gains",
    "find_increases",
    "find_stationary_points",
    "monitor_history",
    "region_of_attraction",
    "register",
]
