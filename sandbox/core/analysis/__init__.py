"""Stability analysis of the thesis's fields and laws: data out, no drawing.

- :mod:`~sandbox.core.analysis.field`: the composite potential one robot sees.
- :mod:`~sandbox.core.analysis.stationary`: stationary points (Definition 4).
- :mod:`~sandbox.core.analysis.curvature`: Theorem 2.2.1's curvature test.
- :mod:`~sandbox.core.analysis.attraction`: Pc and the region M of Lemma 2.3.3.
- :mod:`~sandbox.core.analysis.conditions`: the theorem-condition registry.
- :mod:`~sandbox.core.analysis.lyapunov`: monitors of V along a trace.

Basin maps (simulation) live in :mod:`sandbox.sim.batch`.
"""

from sandbox.core.analysis.attraction import (
    RegionOfAttraction,
    centripetal_threshold,
    region_of_attraction,
)
from sandbox.core.analysis.conditions import (
    CONDITIONS,
    Condition,
    ConditionInputs,
    ConditionResult,
    check_conditions,
    register,
)
from sandbox.core.analysis.curvature import CurvatureTest, curvature_test
from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.lyapunov import Increase, find_increases, monitor_history
from sandbox.core.analysis.stationary import (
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
    "centripetal_threshold",
    "check_conditions",
    "curvature_test",
    "find_increases",
    "find_stationary_points",
    "monitor_history",
    "region_of_attraction",
    "register",
]
