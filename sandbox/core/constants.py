"""The numerical constants the core shares, in one place.

Each is a fact of the numerics, not of the thesis: change one here and every
module that divides, normalises or cuts off follows.
"""

from __future__ import annotations

__all__ = ["BARRIER_FLOOR", "CLEARANCE_REACH", "DIVISION_FLOOR", "TINY"]

#: Norms and curvature radii below this count as zero (directions, Hessians).
TINY = 1e-12

#: Clearances are floored at this fraction of the repelling range ``D`` where a
#: finite barrier gradient is needed (the value stays +∞ for ``d ≤ 0``, (2.1.5)).
BARRIER_FLOOR = 1e-9

#: Denominators are floored here before dividing (a zero vector scales to zero).
DIVISION_FLOOR = 1e-300

#: Clearance (m) up to which the engine's collision distances are exact for a
#: controller that declares no field (one with a field gets its range ``D``).
CLEARANCE_REACH = 1.0
