"""The heading the Ch. 5 avoidance law (5.3.16) steers to: the thesis's, or along the boundary.

(5.3.16) steers the heading ``θr`` to the line of sight ``φoir`` from the obstacle to
the robot, straight away from it (Fig. 5.3; the bold arrows of Fig. 5.4), with the
feed-forward ``φ̇oir`` of (5.2.7).  With the switch of §5.3.3 that rule chatters
whenever the target lies behind the obstacle, ``Θ(φrg − φoir) > π/2`` (the
"transient process" of §5.3.3): avoidance turns the robot away, the clearance
exceeds ``Do``, tracking (5.3.1) turns it straight back through the band, and so on
(Fig. 5.5: 75 U-turns).  A band ``h`` on the exit shortens the train but cannot end
it, because each exit still faces the obstacle.

The gain ``avoidance`` of :class:`~sandbox.core.controllers.polar.controller.PolarParams`
selects the heading ``ψ`` that ``ωr = sat(−koΦ(θr − ψ) + ψ̇, ω̄r)`` tracks:

- ``"radial"`` — the thesis's (5.3.16): ``ψ = φoir``, ``ψ̇ = φ̇oir`` (5.2.7).
- ``"tangential"`` — boundary following (a departure from the thesis): the heading
  may deviate from the outward normal by at most ``β(c) = (π/2)·min(c/Do, 2)``, a
  cone that is the half-plane of non-approaching headings at the switching
  clearance ``c = Do``, shrinks to the thesis's radial heading as ``c → 0`` and opens
  beyond ``Do`` (so a robot that drifts outward is pulled back to ``c = Do``).
  If the target's line of sight lies in the cone, ``|Φ(φrg − φoir)| ≤ β`` ("the
  target is visible"), ``ψ = φrg`` with ``ψ̇ = φ̇rg`` (5.2.6): the robot heads for the
  target, its clearance grows, it leaves the band at ``Do + h`` and tracking
  (5.3.1) continues on the same heading.  Otherwise ``ψ = φoir + σβ(c)``, the edge
  of the cone on the side ``σ`` of the target, with ``ψ̇ = φ̇oir + σβ′(c)·ċ`` and
  ``ċ = ρ̇oir`` (5.2.7).  ``σ = sgn Φ(φ̂ − φoir)`` with ``φ̂`` the line of sight to
  where the target will be ``τ = (π/2)(Do + Rr)/v̄r`` later (the time a quarter
  round; for a static target ``φ̂ = φrg``, and a tie ``Θ = π``, as in Fig. 5.5, goes
  to ``σ = +1``): a target moving through the obstacle is met where it comes out.
  ``σ`` is kept while the target stays hidden and reverses only once ``φ̂`` is at
  least ``π/4`` (:data:`REVERSE`) from straight behind on the other side, so the
  robot neither dithers at a tie nor goes the long way round.

With ``ψ`` in the cone the clearance rate obeys ``ρ̇oir ≥ v̄r cos β(c) − voi``
(5.2.7): for ``voi < v̄r/2`` (Assumption 10) a head-on obstacle cannot push the
clearance below ``2Do/3`` (``cos β = 1/2``) once the heading has converged, which it
does as in (5.3.17).  The heading error still obeys (5.3.8) while unsaturated,
``d/dt Φ(θr − ψ) = −koΦ``.  The switch itself (entry at ``Do``, exit beyond ``Do + h``)
is unchanged; use ``h > 0`` with this heading (at ``h = 0`` the exit is the cone's
equilibrium ``c = Do`` and the robot flickers across it, with small turns).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from sandbox.core.robots.models import wrap_angle
from sandbox.core.types import Array, BoolArray

__all__ = ["avoidance_heading", "cone_half_angle", "side_line_of_sight"]

#: β(c) = (π/2)·min(c/Do, CONE_OPEN): at c = 2Do every heading is allowed.
CONE_OPEN = 2.0
#: σ reverses once the target is this far (rad) from straight behind on the other side.
REVERSE = 0.25 * math.pi


def side_line_of_sight(
    q: Array, goal: Array, goal_velocity: Array, Do: float, radius: float, v_bar: float
) -> Array:
    """The line of sight that picks ``σ``: to the target ``τ = (π/2)(Do + Rr)/v̄r`` ahead.

    ``τ`` is the time the robot takes a quarter round a point obstacle at clearance
    ``Do``; for a static target it is the line of sight ``φrg`` itself.
    """
    lead = 0.5 * math.pi * (Do + radius) / v_bar
    ahead = goal + lead * goal_velocity - q
    return np.arctan2(ahead[:, 1], ahead[:, 0])


def cone_half_angle(clear: Array, Do: float) -> tuple[Array, Array]:
    """``β(c) = (π/2)·clip(c/Do, 0, 2)`` and its slope ``β′(c)`` (0 outside the ramp)."""
    ratio = clear / Do
    beta = 0.5 * math.pi * np.clip(ratio, 0.0, CONE_OPEN)
    slope = np.where((ratio > 0.0) & (ratio < CONE_OPEN), 0.5 * math.pi / Do, 0.0)
    return beta, slope


def avoidance_heading(
    mode: str,
    phi_oir: Array,
    phi_oir_dot: Array,
    clear: Array,
    clear_rate: Array,
    phi_rg: Array,
    phi_rg_dot: Array,
    phi_side: Array,
    Do: float,
    side: npt.NDArray[np.int64],
) -> tuple[Array, Array, npt.NDArray[np.int64], BoolArray]:
    """The heading ``ψ`` of (5.3.16) or of boundary following, per robot (module doc).

    ``phi_side`` is the line of sight to the target's predicted position, which picks
    the side ``σ``; ``side`` is the previous step's ``σ`` (0: none kept).  Returns ``ψ``,
    ``ψ̇``, the ``σ`` to keep (0 where the target is visible) and the visible mask.
    """
    if mode == "radial":
        n = phi_oir.shape[0]
        return phi_oir, phi_oir_dot, np.zeros(n, dtype=np.int64), np.zeros(n, dtype=bool)
    beta, slope = cone_half_angle(clear, Do)
    offset = wrap_angle(phi_rg - phi_oir)
    visible = np.abs(offset) <= beta
    ahead = wrap_angle(phi_side - phi_oir)
    fresh = np.where(ahead < 0.0, -1, 1)
    # Keep σ unless the target is clearly on the other side (by REVERSE from behind).
    keep_side = (side != 0) & ((fresh == side) | (np.abs(ahead) > math.pi - REVERSE))
    sigma = np.where(keep_side, side, fresh)
    psi = np.where(visible, phi_rg, phi_oir + sigma * beta)
    psi_dot = np.where(visible, phi_rg_dot, phi_oir_dot + sigma * slope * clear_rate)
    keep = np.where(visible, 0, sigma).astype(np.int64)
    return psi, psi_dot, keep, visible
