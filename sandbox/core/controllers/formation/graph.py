"""The cooperative layer of Ch. 6: S(t), its gains and the consensus states.

- **S(t)** (6.4.2), augmented with the hand-off vehicle X0 as row/column 0 (6.4.6):
  binary, ``sii = 1``, ``s0j = 0`` (X0 hears nobody), piecewise constant.  The
  schedule is the scenario's (:mod:`~sandbox.core.controllers.formation.params`):
  a fixed graph, graphs switched at given times (optionally periodic), or a graph
  drawn every ``dwell`` seconds among candidates by a generator seeded with
  ``(seed, k)`` for the k-th interval, so S(t) is a pure function of t.
- **Gains** (6.4.3)/(6.4.7): ``Gij = sij/Σ_l sil · Kc``, so
  ``Ui = Σ_j sij/Σ_l sil · Kc Yj``; as rows, ``U = W Y Kcᵀ`` with ``W`` the
  row-normalised S̄.
- **Consensus** (6.4.10)–(6.4.11): ``Ẋµ = λ(−Xµ + Uµ)``, ``Yµ = Xµ``; X0 obeys
  ``Ẋ0 = −X0 + Kc X0`` from ``X0(t0) = c0·1``, i.e. stays at ``c0·1`` (Kc is row
  stochastic).  Integrated with RK4 over each step (S is constant within a step).
- **Sequential completeness** (Theorem 1, Corollary 1), as validation checks it:
  every agent must be reachable from X0 along the links that are in force
  infinitely often: the fixed graph; for timed graphs without a period the last one
  (it holds forever), with a period the union over the period; for random
  switching the union of the candidates (each recurs with probability 1).
"""

from __future__ import annotations

import numpy as np

from sandbox.core.controllers.formation.params import (
    Edge,
    FixedSchedule,
    FormationTeam,
    RandomSchedule,
    TimedSchedule,
)
from sandbox.core.types import Array

__all__ = [
    "agents",
    "consensus_step",
    "edges_at",
    "link_matrix",
    "never_connected",
    "recurring_edges",
    "schedule_faults",
    "switch_index",
]


def agents(team: FormationTeam) -> tuple[str, ...]:
    """The team's agent ids in the order of ``offsets`` (rows 1..m of S̄)."""
    return tuple(team.offsets)


def switch_index(team: FormationTeam, t: float) -> int:
    """Index k of the interval ``[t_k, t_{k+1})`` that holds ``t`` (changes when S switches)."""
    s = team.schedule
    if isinstance(s, FixedSchedule):
        return 0
    if isinstance(s, RandomSchedule):
        return int(np.floor(t / s.dwell + 1e-9))
    times = [g.t for g in s.graphs]
    cycle = 0
    if s.period is not None:
        cycle = int(np.floor(t / s.period + 1e-9))
        t = t - cycle * s.period
    k = int(np.searchsorted(times, t + 1e-9, side="right")) - 1
    return cycle * len(times) + max(k, 0)


def edges_at(team: FormationTeam, t: float) -> tuple[Edge, ...]:
    """The links in force at ``t``."""
    s = team.schedule
    if isinstance(s, FixedSchedule):
        return s.edges
    k = switch_index(team, t)
    if isinstance(s, RandomSchedule):
        rng = np.random.default_rng([s.seed, k])
        return s.graphs[int(rng.integers(len(s.graphs)))]
    return s.graphs[k % len(s.graphs)].edges


def link_matrix(team: FormationTeam, edges: tuple[Edge, ...]) -> Array:
    """S̄ ``(m+1, m+1)`` of (6.4.6) for ``edges``: row i = who agent i hears; 0 is X0."""
    index = {a: i + 1 for i, a in enumerate(agents(team))}
    index[team.leader] = 0
    m = len(index)
    s = np.eye(m)
    for a, b in edges:
        i, j = index.get(a), index.get(b)
        if i is None or j is None or i == j:
            continue
        if i != 0:
            s[i, j] = 1.0
        if j != 0:
            s[j, i] = 1.0
    return s


def _rates(x: Array, w: Array, kc: Array, lam: float) -> Array:
    rates = lam * (w @ x @ kc.T - x)
    rates[0] = x[0] @ kc.T - x[0]  # X0: Ẋ0 = −X0 + Kc X0, zero at c0·1
    return rates  # type: ignore[no-any-return]


def consensus_step(x: Array, s: Array, kc: Array, lam: float, dt: float) -> Array:
    """X̄ ``(m+1, dim)`` (row 0 is X0) advanced by ``dt`` under (6.4.7), (6.4.11) (RK4)."""
    w = s / s.sum(axis=1, keepdims=True)
    k1 = _rates(x, w, kc, lam)
    k2 = _rates(x + 0.5 * dt * k1, w, kc, lam)
    k3 = _rates(x + 0.5 * dt * k2, w, kc, lam)
    k4 = _rates(x + dt * k3, w, kc, lam)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)  # type: ignore[no-any-return]


def recurring_edges(team: FormationTeam) -> tuple[Edge, ...]:
    """The links in force infinitely often (see the module doc)."""
    s = team.schedule
    if isinstance(s, FixedSchedule):
        return s.edges
    if isinstance(s, RandomSchedule):
        return tuple(e for g in s.graphs for e in g)
    if s.period is None:
        return s.graphs[-1].edges
    return tuple(e for g in s.graphs for e in g.edges)


def never_connected(team: FormationTeam) -> tuple[str, ...]:
    """Agents no path of recurring links joins to X0: S̄ is not sequentially complete."""
    s = link_matrix(team, recurring_edges(team))
    reached = np.zeros(len(s), dtype=bool)
    reached[0] = True
    frontier = [0]
    while frontier:
        j = frontier.pop()
        for i in np.flatnonzero((s[:, j] > 0) & ~reached):
            reached[i] = True
            frontier.append(int(i))
    return tuple(a for a, ok in zip(agents(team), reached[1:], strict=True) if not ok)


def schedule_faults(team: FormationTeam, dim: int) -> list[tuple[tuple[str | int, ...], str]]:
    """What makes ``team`` unusable, as ``(path inside the block, message)`` pairs."""
    faults: list[tuple[tuple[str | int, ...], str]] = []
    known = set(agents(team)) | {team.leader}
    s = team.schedule
    graphs: list[tuple[tuple[str | int, ...], tuple[Edge, ...]]]
    if isinstance(s, FixedSchedule):
        graphs = [(("schedule", "edges"), s.edges)]
    elif isinstance(s, TimedSchedule):
        graphs = [(("schedule", "graphs", k, "edges"), g.edges) for k, g in enumerate(s.graphs)]
        times = [g.t for g in s.graphs]
        if times[0] != 0.0:
            faults.append((("schedule", "graphs", 0, "t"), "the first graph must start at t = 0"))
        for k in range(1, len(times)):
            if times[k] <= times[k - 1]:
                faults.append((("schedule", "graphs", k, "t"), "switching times must increase"))
        if s.period is not None and s.period <= times[-1]:
            faults.append((("schedule", "period"), "the period must exceed the last t"))
    else:
        graphs = [(("schedule", "graphs", k), g) for k, g in enumerate(s.graphs)]
    for path, edges in graphs:
        for e, (a, b) in enumerate(edges):
            for side, rid in enumerate((a, b)):
                if rid not in known:
                    faults.append(((*path, e, side), f"{rid!r} is neither an agent nor the leader"))
            if a == b:
                faults.append(((*path, e), "a link joins two different ids"))
    if not faults:
        lonely = never_connected(team)
        if lonely:
            faults.append(
                (
                    ("schedule",),
                    "S(t) is not sequentially complete: agent(s) "
                    + ", ".join(repr(a) for a in lonely)
                    + " never connected (directly or through others) to the hand-off "
                    f"vehicle X0 (the leader {team.leader!r}) by the links in force "
                    "infinitely often",
                )
            )
    kc = np.asarray(team.Kc, dtype=float)
    if kc.ndim != 2 or kc.shape != (dim, dim):
        faults.append((("Kc",), f"Kc must be a {dim} × {dim} matrix (the output dimension)"))
    else:
        if np.any(kc < 0):
            faults.append((("Kc",), "Kc must be nonnegative"))
        for r, row in enumerate(kc):
            if abs(row.sum() - 1.0) > 1e-9:
                faults.append(
                    (("Kc", r), f"Kc is not row stochastic: row {r} sums to {row.sum():g}")
                )
    ids = agents(team)
    for i, a in enumerate(ids):
        for b in ids[i + 1 :]:
            gap = float(np.hypot(*np.subtract(team.offsets[a], team.offsets[b])))
            if gap < team.rho_s:
                faults.append(
                    (
                        ("offsets", b),
                        f"the slots of {a!r} and {b!r} are {gap:g} m apart, less than "
                        f"rho_s = {team.rho_s:g} m (§6.4.5 needs ‖Od_i − Od_j‖ ≥ ρs)",
                    )
                )
    return faults
