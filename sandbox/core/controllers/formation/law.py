"""The single-agent law (6.3.5) with every obstacle and every other agent (6.4.15).

For agent µ tracking its virtual leader ``(qg, vg, v̇g)`` and each *pair* — an
obstacle ``i`` or another agent ``j`` — with clearance ``d`` (centre distance
minus both radii for an agent), outward normal ``n = ∇d`` and velocity ``vo``::

    u = −∇Pa(qr − qg) − ξ(vr − vg) + v̇g
        + Σ_pairs [ −∇Pr + fd T − η̇‖vg − vo‖² − 2η (vg − vo)ᵀ(v̇g − v̇o) ]

- ``Pa = (ka/2)‖s‖²`` (Ch. 4's (4.3.5)) up to ``‖s‖ = e_max``, linear beyond
  (``∇Pa = ka·e_max·s/‖s‖``; **Interpretation:** (6.3.2) asks only for a finite
  ``∇Pa``, and an unbounded pull of a leader kilometres away, e.g. through a block in
  scenario A, would press the agent against the barrier until a step of ``dt`` can
  no longer resolve it); ``ξ = 2ζ√ka`` (Lemma 3: with this Pa,
  ``β(s) = (ξ/2)s`` gives ``βᵀβ``-free algebra ``∇Pa = (ξ/2)β`` iff ``ξ² = 4ka``, and
  then ``ż2 = −(ξ/2)z2``; the text drops the minus).
- ``Pr`` is (4.3.7)'s log barrier ``kr(ln(D/d) − (D − d)/D)`` of range ``D``
  (obstacles) or ``ρs − Rµ − Rj`` (agents: active while the centres are closer than
  ρs, §6.4.5).  ``∇Pr = Pr'(d)n``, ``∇²Pr = Pr''(d)nnᵀ + Pr'(d)∇²d``.
- ``T`` (6.3.4): the unit tangent ``±n⊥`` (so ``∇Prᵀ T = 0``) on the goal side,
  ``(qg − qr)ᵀT ≥ 0`` i.e. ``−∇Paᵀ T ≥ 0``.  **Interpretation:** the side is chosen
  when the agent enters the pair's range and kept while it stays in (as Ch. 4 fixes
  q'g at entry): on a flat face with the goal straight behind it the goal-ward side
  flips with every sideways step and the agent would stall.  When the goal is within
  ±6° of straight behind (``|(qg − qr)ᵀT| < 0.1‖qg − qr‖``) at entry, the side is
  the one the agent already is on relative to the obstacle's reference point (its
  centre).  ``fd = kd(1 − d/Drange)`` inside the range, 0 outside.
- ``η = keta·∇Pr/kr`` (the form of (4.3.7) again): zero outside the range, and
  ``ηᵀ∇Pr/‖∇Pr‖ = keta‖∇Pr‖/kr → ∞`` at the obstacle (6.3.6)–(6.3.7).
- **Interpretation:** the text's ``η(qrµ − qoi)‖vgµ − voi‖²`` lost its dot: the
  error system of Lemma 1's proof has ``η̇ = (∂η/∂s)(vrµ − voi)`` there, i.e. the two
  η terms are ``−d/dt[η‖vg − vo‖²]`` and
  ``V1 = ½‖vr − vg + Σ η‖vg − vo‖²‖² + Pa + ΣPr`` of Lemma 2.  Agents' accelerations
  are not communicated: ``v̇o = 0`` for them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sandbox.core.constants import BARRIER_FLOOR
from sandbox.core.fields.potentials import log_barrier_profile
from sandbox.core.types import Array, BoolArray
from sandbox.core.world import WorldView

__all__ = ["LawTerms", "Pairs", "law", "pairs"]


@dataclass(frozen=True)
class Pairs:
    """Everything agent rows ``N`` face: ``K`` obstacles then agents.

    ``d``, ``D`` ``(N, K)``; ``n``, ``vo``, ``ao`` ``(N, K, dim)``; ``H`` ``(N, K, dim, dim)``
    the Hessian of ``d``; ``ref`` ``(K, dim)`` reference points (centres);
    ``agent`` ``(K,)`` True for the other agents' columns.
    """

    d: Array
    D: Array
    n: Array
    H: Array
    vo: Array
    ao: Array
    ref: Array
    agent: BoolArray


@dataclass(frozen=True)
class LawTerms:
    """The command and its parts, for telemetry."""

    u: Array
    Pa: Array
    Pr: Array
    lyapunov: Array
    avoiding: BoolArray
    detour: Array
    eta_push: Array
    side: Array


def pairs(world: WorldView, q: Array, D: float, peer_range: Array | None) -> Pairs:
    """The obstacles (range ``D``) and other agents (``peer_range`` ``(N, P)``) of rows ``q``.

    ``peer_range`` is ``None`` to ignore the peers; peer columns are the robots of
    ``world.peers`` in order, a row's own column masked by an infinite clearance.
    """
    n, dim = q.shape
    dist = world.clearance(q, hessian=True, cutoff=D)
    m = dist.value.shape[1]
    d, nrm = dist.value, dist.normal
    hess = dist.hessian if dist.hessian is not None else np.zeros((n, m, dim, dim))
    vo = np.broadcast_to(world.obstacle_velocity, (n, m, dim))
    ao = np.broadcast_to(world.obstacle_accel, (n, m, dim))
    rng = np.full((n, m), D)
    agent = np.zeros(m, dtype=bool)
    ref = world.obstacles.reference
    peers = world.peers
    if peers is not None and peer_range is not None:
        rel = q[:, None, :] - peers.position[None, :, :]
        rho = np.sqrt(np.add.reduce(rel * rel, axis=2))
        safe = np.maximum(rho, 1e-12)
        pn = rel / safe[:, :, None]
        pd = rho - peers.radius[None, :] - world.radius
        pd[np.arange(n), peers.index] = np.inf
        eye = np.eye(dim)
        ph = (eye - pn[..., :, None] * pn[..., None, :]) / safe[:, :, None, None]
        pv = np.broadcast_to(peers.velocity, (n, len(peers.ids), dim))
        d = np.concatenate([d, pd], axis=1)
        nrm = np.concatenate([nrm, pn], axis=1)
        hess = np.concatenate([hess, ph], axis=1)
        vo = np.concatenate([vo, pv], axis=1)
        ao = np.concatenate([ao, np.zeros_like(pv)], axis=1)
        rng = np.concatenate([rng, peer_range], axis=1)
        agent = np.concatenate([agent, np.ones(len(peers.ids), dtype=bool)])
        ref = np.concatenate([ref, peers.position])
    return Pairs(d, rng, nrm, hess, vo, ao, ref, agent)


def _profile(d: Array, D: Array, kr: float) -> tuple[Array, Array, Array]:
    """Log barrier (4.3.7) of per-pair range ``D``: value, Pr'(d), Pr''(d)."""
    active = d < D
    safe_D = np.where(np.isfinite(D), D, 1.0)
    dd = np.clip(d, BARRIER_FLOOR * safe_D, safe_D)  # beyond D the pair is inactive
    value, d1, d2 = log_barrier_profile(dd / safe_D, 1.0, kr)
    # Pr(d; D) = kr(ln(D/d) − (D − d)/D) depends on d/D only: rescale the derivatives.
    value = np.where(active, value, 0.0)
    value[d <= 0.0] = np.inf
    assert d2 is not None
    return value, np.where(active, d1 / safe_D, 0.0), np.where(active, d2 / safe_D**2, 0.0)


def law(
    q: Array,
    v: Array,
    qg: Array,
    vg: Array,
    ag: Array,
    p: Pairs,
    side: Array,
    *,
    ka: float,
    e_max: float,
    xi: float,
    kr: float,
    kd: float,
    keta: float,
) -> LawTerms:
    """(6.3.5) summed over the pairs, as in (6.4.15) (see the module doc).

    ``side`` ``(N, K)``: the detour sides kept from the previous step (±1, 0 where
    the agent was outside the pair's range); the updated ones are returned.
    """
    e1, e2 = q - qg, v - vg
    err = np.sqrt(np.add.reduce(e1 * e1, axis=1))
    far = err > e_max
    scale = np.where(far, e_max / np.maximum(err, 1e-300), 1.0)
    u = -ka * scale[:, None] * e1 - xi * e2 + ag
    Pa = np.where(far, ka * e_max * (err - 0.5 * e_max), 0.5 * ka * err * err)
    pr, d1, d2 = _profile(p.d, p.D, kr)
    active = p.d < p.D
    grad = d1[..., None] * p.n  # ∇Pr (N, K, dim)
    nn = p.n[..., :, None] * p.n[..., None, :]
    hess = d2[..., None, None] * nn + d1[..., None, None] * p.H  # ∇²Pr
    tangent = np.stack([-p.n[..., 1], p.n[..., 0]], axis=-1)  # left of n
    goalward = np.einsum("nkd,nd->nk", tangent, qg - q)
    here = np.einsum("nkd,nkd->nk", tangent, q[:, None, :] - p.ref[None, :, :])
    ahead = np.abs(goalward) < 0.1 * err[:, None]
    decide = np.where(ahead, np.where(here < 0.0, -1.0, 1.0), np.where(goalward < 0, -1.0, 1.0))
    if side.shape != active.shape:
        side = np.zeros(active.shape)
    side = np.where(active, np.where(side == 0.0, decide, side), 0.0)
    tangent = tangent * side[..., None]
    safe_D = np.where(np.isfinite(p.D), p.D, 1.0)
    fd = np.where(active, kd * (1.0 - np.clip(p.d, 0.0, None) / safe_D), 0.0)
    w = vg[:, None, :] - p.vo  # vg − vo
    w_dot = ag[:, None, :] - p.ao
    w2 = np.add.reduce(w * w, axis=2)
    eta = (keta / kr) * grad
    eta_dot = (keta / kr) * np.einsum("nkij,nkj->nki", hess, v[:, None, :] - p.vo)
    ww = np.add.reduce(w * w_dot, axis=2)
    per_pair = -grad + fd[..., None] * tangent - eta_dot * w2[..., None] - 2.0 * eta * ww[..., None]
    per_pair = np.where(active[..., None], per_pair, 0.0)
    u = u + per_pair.sum(axis=1)
    offset = (eta * w2[..., None]).sum(axis=1)
    z = e2 + offset
    Pr = np.where(active, pr, 0.0).sum(axis=1)
    lyap = 0.5 * np.add.reduce(z * z, axis=1) + Pa + Pr
    detour = (fd[..., None] * tangent).sum(axis=1)
    return LawTerms(u, Pa, Pr, lyap, np.any(active, axis=1), detour, -offset, side)
