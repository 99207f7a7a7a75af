"""Formation of networked agents with collision avoidance (Ch. 6, (6.3.5), §6.4).

Each agent ``µ`` is a double integrator ``q̈rµ = urµ`` (6.2.1), or a dynamic
unicycle made one by the compensator (6.4.12)–(6.4.14) of
:mod:`sandbox.core.robots.models`, and runs the single-agent law (6.3.5) against every
obstacle and every other agent (6.4.15) (:mod:`~sandbox.core.controllers.formation.law`)
to track its own virtual leader ``qgµ``.  Without a team (no scenario ``formation``
block) ``qgµ`` is the robot's target: scenario A of §6.5.  With a team
(:class:`~sandbox.core.controllers.formation.params.FormationTeam`):

- **Leader frame** (6.4.8)–(6.4.9): ``o_y`` is the leader's unit velocity
  (forward), ``o_x = o_y`` turned −90° (right); the last heading is kept while the
  leader rests.  Slot ``Odµ = Od + dxµ o_x + dyµ o_y`` with ``Od`` the leader
  target; its velocity uses the turn rate ``ω = (o_y × v̇d)/‖vd‖`` and its
  acceleration ``v̇d − ω²(dxµ o_x + dyµ o_y)`` (ω̇ neglected: zero along the
  straight legs of a waypoint path, where the frame turns at once at a corner).
- **Consensus** (6.4.10)–(6.4.11), (6.4.7) (:mod:`~sandbox.core.controllers.formation.graph`):
  **Interpretation:** ``Xµ`` is the commanded value of ``Oµ − Odµ``, started at the
  measured one (``Xµ(t0) = Oµ(t0) − Odµ(t0)``) and driven by
  ``Ẋµ = λ(−Xµ + Σ_j sµj/Σ_l sµl · Kc Yj)`` over the augmented S̄(t) with the
  hand-off vehicle ``X0 = c0·1``.  The virtual leader is ``qgµ = Odµ + Xµ`` with
  ``vgµ = v_Odµ + Ẋµ`` and ``v̇gµ = v̇_Odµ + Ẍµ``; the vehicle-level law makes the
  measured ``Oµ − Odµ`` follow ``Xµ`` and leaves it only to avoid collisions.  The
  states depend on the schedule only, so every batch of the team integrates the
  same values.

Telemetry: points ``slot`` (``Odµ``) and ``virtual_leader`` (``qgµ``); segments
``links`` (one per link of S(t) this agent hears, to the other agent or to the
leader for X0); scalars ``formation_error`` ``‖Oµ − Odµ‖``, ``tracking_error``
``‖qrµ − qgµ‖``, ``consensus_x``/``consensus_y`` (``Xµ``), ``consensus_residual``
(``max_j ‖Xµ − Xj‖`` over the agents), ``handoff_residual`` (``‖Xµ − X0‖``),
``peer_clearance`` and ``graph`` (the switching index k); the event
``graph_switch`` when S(t) changes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sandbox.core.controllers.channels import Channel, Links, Marker, event, point, scalar
from sandbox.core.controllers.common import POTENTIAL_CHANNELS, clip_norm
from sandbox.core.controllers.formation.graph import (
    agents,
    consensus_step,
    edges_at,
    link_matrix,
    switch_index,
)
from sandbox.core.controllers.formation.law import law, pairs
from sandbox.core.controllers.formation.params import FormationParams, FormationTeam
from sandbox.core.controllers.registry import ControllerSpec, FieldSpec
from sandbox.core.palette import AMBER, SKY, TEAL
from sandbox.core.rows import row_norm
from sandbox.core.types import Array, Command, RobotState, Telemetry
from sandbox.core.world import WorldView

__all__ = ["SPEC", "FormationMemory", "init", "leader_frame", "slots", "step"]

TRACK, AVOID = 0, 1


@dataclass(frozen=True)
class FormationMemory:
    """The team's consensus states ``x`` ``(m+1, dim)`` (row 0 is X0, empty without a
    team), the leader's last forward direction, the switching index ``k`` in force
    and its S̄ ``s``, and the detour sides ``side`` ``(N, K)`` kept per pair
    (:func:`~sandbox.core.controllers.formation.law.law`)."""

    x: Array
    forward: Array
    k: int
    s: Array
    side: Array


def _params(params: FormationParams | tuple[FormationParams, ...]) -> FormationParams:
    return params[0] if isinstance(params, tuple) else params


def leader_frame(vel: Array, acc: Array, last: Array) -> tuple[Array, Array, float]:
    """``(o_x, o_y, ω)``: right and forward unit vectors of the leader frame, turn rate."""
    speed = float(np.hypot(vel[0], vel[1]))
    if speed < 1e-9:
        fwd = last
        omega = 0.0
    else:
        fwd = vel / speed
        omega = float(fwd[0] * acc[1] - fwd[1] * acc[0]) / speed
    right = np.array([fwd[1], -fwd[0]])
    return right, np.asarray(fwd, dtype=float), omega


def slots(team: FormationTeam, world: WorldView, forward: Array) -> tuple[Array, Array, Array]:
    """Every agent's slot ``Odµ``, its velocity and acceleration, ``(m, dim)`` each (6.4.9)."""
    lead, vel, acc = world.goal[0], world.goal_velocity[0], world.goal_accel[0]
    right, fwd, omega = leader_frame(vel, acc, forward)
    d = np.array([team.offsets[a] for a in agents(team)], dtype=float)
    rel = d[:, :1] * right + d[:, 1:] * fwd
    turn = np.stack([-rel[:, 1], rel[:, 0]], axis=1)  # ω × rel
    return lead + rel, vel + omega * turn, acc - omega**2 * rel


def _rows(team: FormationTeam, world: WorldView) -> np.ndarray:
    """For each batch row, its agent index 1..m in S̄ (0 if the robot is not in the team)."""
    peers = world.peers
    assert peers is not None, "the formation controller needs its peers"
    order = {a: i + 1 for i, a in enumerate(agents(team))}
    return np.array([order.get(peers.ids[i], 0) for i in peers.index], dtype=np.intp)


def _forward0(world: WorldView) -> Array:
    vel = world.goal_velocity[0] if len(world.goal_velocity) else np.zeros(2)
    speed = float(np.hypot(vel[0], vel[1]))
    return vel / speed if speed > 1e-9 else np.array([0.0, 1.0])


def init(
    state: RobotState, world: WorldView, params: FormationParams | tuple[FormationParams, ...]
) -> FormationMemory:
    team = _params(params).team
    forward = _forward0(world)
    if team is None:
        return FormationMemory(
            np.zeros((0, state.dim)), forward, 0, np.zeros((0, 0)), np.zeros((state.n, 0))
        )
    slot, _, _ = slots(team, world, forward)
    peers = world.peers
    assert peers is not None, "the formation controller needs its peers"
    x = np.full((len(slot) + 1, state.dim), team.c0)
    for i, a in enumerate(agents(team)):
        if a in peers.ids:
            x[i + 1] = peers.position[peers.ids.index(a)] - slot[i]
    s = link_matrix(team, edges_at(team, world.t))
    return FormationMemory(x, forward, switch_index(team, world.t), s, np.zeros((state.n, 0)))


def _team_reference(
    team: FormationTeam, world: WorldView, memory: FormationMemory, state: RobotState
) -> tuple[tuple[Array, Array, Array], dict[str, Array], FormationMemory, dict[str, Array]]:
    """Virtual leaders, telemetry scalars and points, and the advanced memory."""
    n = state.n
    rows = _rows(team, world)
    slot, slot_v, slot_a = slots(team, world, memory.forward)
    _, forward, _ = leader_frame(world.goal_velocity[0], world.goal_accel[0], memory.forward)
    k = switch_index(team, world.t)
    s = memory.s if k == memory.k else link_matrix(team, edges_at(team, world.t))
    kc = np.asarray(team.Kc, dtype=float)
    w = s / s.sum(axis=1, keepdims=True)
    x = memory.x
    xdot = team.lam * (w @ x @ kc.T - x)
    xdot[0] = 0.0
    xddot = team.lam * (w @ xdot @ kc.T - xdot)
    xddot[0] = 0.0
    agent = rows > 0
    ai = np.maximum(rows - 1, 0)
    qg = np.where(agent[:, None], slot[ai] + x[rows], world.goal)
    vg = np.where(agent[:, None], slot_v[ai] + xdot[rows], world.goal_velocity)
    ag = np.where(agent[:, None], slot_a[ai] + xddot[rows], world.goal_accel)
    x_next = x if world.dt <= 0 else consensus_step(x, s, kc, team.lam, world.dt)
    spread = np.linalg.norm(x[1:, None, :] - x[None, 1:, :], axis=2).max(axis=1)
    peers = world.peers
    assert peers is not None
    # Link segments: from this agent to each id it hears (the leader stands for X0).
    where = np.vstack([world.goal[:1], np.full((len(slot), state.dim), np.nan)])
    for i, a in enumerate(agents(team)):
        if a in peers.ids:
            where[i + 1] = peers.position[peers.ids.index(a)]
    heard = s[rows] * (1.0 - np.eye(len(s))[rows])
    seg = np.full((n, len(s), 2, state.dim), np.nan)
    on = (heard > 0) & agent[:, None]
    seg[:, :, 0, :] = np.where(on[..., None], state.position[:, None, :], np.nan)
    seg[:, :, 1, :] = np.where(on[..., None], where[None, :, :], np.nan)
    nan = np.full(n, np.nan)
    scalars = {
        "formation_error": np.where(agent, row_norm(state.position - slot[ai]), nan),
        "consensus_x": np.where(agent, x[rows, 0], nan),
        "consensus_y": np.where(agent, x[rows, 1], nan),
        "consensus_residual": np.where(agent, spread[ai], nan),
        "handoff_residual": np.where(agent, row_norm(x[rows] - x[0]), nan),
        "graph": np.full(n, float(k)),
    }
    extra = {"slot": np.where(agent[:, None], slot[ai], np.nan), "links": seg}
    switched = np.full(n, k != memory.k)
    return (
        (qg, vg, ag),
        {**scalars, "switched": switched.astype(float)},
        FormationMemory(x_next, forward, k, s, memory.side),
        extra,
    )


def step(
    state: RobotState,
    world: WorldView,
    t: float,
    params: FormationParams | tuple[FormationParams, ...],
    memory: FormationMemory,
) -> tuple[Command, FormationMemory, Telemetry]:
    """(6.3.5) + (6.4.15) for a batch (see the module doc)."""
    p = _params(params)
    team = p.team
    q, v = state.position, state.velocity
    n = state.n
    scalars: dict[str, Array] = {}
    points: dict[str, Array] = {}
    segments: dict[str, Array] = {}
    switched = np.zeros(n, dtype=bool)
    peer_range = None
    if team is None:
        qg, vg, ag = world.goal, world.goal_velocity, world.goal_accel
        new_memory = memory
        if world.peers is not None:
            peer_range = np.full((n, len(world.peers.ids)), p.D)
    else:
        (qg, vg, ag), scalars, new_memory, extra = _team_reference(team, world, memory, state)
        switched = scalars.pop("switched") > 0
        points["slot"] = extra["slot"]
        segments["links"] = extra["links"]
        peers = world.peers
        assert peers is not None
        member = np.array([i in team.offsets for i in peers.ids])
        both = member[None, :] & member[peers.index][:, None]
        spacing = team.rho_s - peers.radius[None, :] - world.radius
        peer_range = np.where(both, np.broadcast_to(spacing, (n, len(peers.ids))), p.D)
    pr = pairs(world, q, p.D, peer_range)
    terms = law(
        q,
        v,
        qg,
        vg,
        ag,
        pr,
        memory.side,
        ka=p.ka,
        e_max=p.e_max,
        xi=p.xi,
        kr=p.kr,
        kd=p.kd,
        keta=p.keta,
    )
    new_memory = replace(new_memory, side=terms.side)
    u = clip_norm(terms.u, world.limits.max_accel)
    points["virtual_leader"] = qg.copy()
    agent_d = pr.d[:, pr.agent]
    scalars.update(
        {
            "tracking_error": row_norm(q - qg),
            "Pa": terms.Pa,
            "Pr": terms.Pr,
            "peer_clearance": agent_d.min(axis=1) if agent_d.shape[1] else np.full(n, np.nan),
            "detour": row_norm(terms.detour),
        }
    )
    telemetry = Telemetry(
        stage=terms.avoiding.astype(np.int64),
        stage_names=SPEC.stage_names,
        lyapunov=terms.lyapunov,
        points=points,
        scalars=scalars,
        events={"graph_switch": switched},
        segments=segments,
    )
    return Command("accel", u), new_memory, telemetry


def field(params: FormationParams) -> FieldSpec:
    """``Pa = (ka/2)‖q − qg‖²`` (4.3.5), i.e. ``k1 = ka/2``, and (4.3.7) with ``kr``, ``D``."""
    return FieldSpec(0.5 * params.ka, params.kr, params.D, {"k1": "ka/2", "k2": "kr", "D": "D"})


SPEC = ControllerSpec(
    kind="formation",
    title="Formation of networked agents (Ch. 6)",
    chapter="Ch. 6, (6.3.5), (6.4.1)–(6.4.15)",
    params=FormationParams,
    output="accel",
    dims=frozenset({2}),
    stage_names=("track", "avoid"),
    init=init,
    step=step,
    description=(
        "Each agent tracks its virtual leader with (6.3.5): attraction, damping "
        "ξ = 2ζ√ka (one swing at most, Lemma 3), the leader's feed-forward, and for every "
        "obstacle and every other agent (6.4.15) the log-barrier repulsion, a detour "
        "force along the obstacle towards the goal and a push scaled by the squared "
        "leader–obstacle speed. With a scenario formation block the virtual leaders are "
        "slots in the leader's frame plus consensus states Xµ driven over a switching "
        "sensing/communication graph S(t) with a hand-off vehicle X0 (6.4.7), (6.4.11)."
    ),
    field=field,
    lyapunov="V1 = ½‖vr − vg + Σ η‖vg − vo‖²‖² + Pa + Σ Pr (Lemma 2)",
    monitors=(),
    conditions=("lemma-6.3",),
    needs_peers=True,
    tracked="formation_error",
    channels=(
        point("virtual_leader", "virtual leader qg of the agent", TEAL),
        point("slot", "formation slot Odµ", AMBER),
        Channel("links", "segments", "links of the graph S(t) the agent hears", SKY),
        *POTENTIAL_CHANNELS,
        scalar("tracking_error", "‖qr − qg‖ to the virtual leader", "m"),
        scalar("peer_clearance", "clearance to the nearest other agent", "m"),
        scalar("detour", "‖detour force‖ (6.4.15)"),
        scalar("formation_error", "formation error ‖Oµ − Odµ‖", "m"),
        scalar("consensus_x", "consensus state Xµ, x (6.4.7)", "m"),
        scalar("consensus_y", "consensus state Xµ, y (6.4.7)", "m"),
        scalar("consensus_residual", "spread of the consensus states", "m"),
        scalar("handoff_residual", "‖Xµ − X0‖ (6.4.11)", "m"),
        scalar("graph", "index of the graph S(t) in force"),
        event("graph_switch", "the graph S(t) switched"),
    ),
    overlays=(Marker("virtual_leader"), Marker("slot"), Links("links")),
)
