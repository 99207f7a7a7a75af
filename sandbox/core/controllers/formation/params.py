"""Gains and team description of the Ch. 6 formation controller
(:mod:`sandbox.core.controllers.formation.controller`).

:class:`FormationParams` holds the single-agent gains of (6.3.5); the thesis gives
no numbers for them, so the defaults are the sandbox's, chosen for the kilometre
scenes of §6.5 (leader at ≈ 10 m/s): ``ka = 0.04`` (a natural frequency of
0.2 rad/s) with the pull saturated beyond ``e_max = 50`` m, critical damping ``ξ = 2√ka`` (Lemma 3, ``zeta = 1``), the log barrier
of (4.3.7) with ``kr = 100`` and range ``D = 20`` m, detour gain ``kd = 4`` and
``keta = 0.002``.  :class:`FormationTeam` is the cooperative layer (6.4.2)–(6.4.15):
it is not written in a robot's controller but filled in from the scenario's
top-level ``formation`` block, one copy shared by every agent of the team.
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "Edge",
    "FixedSchedule",
    "FormationParams",
    "FormationTeam",
    "RandomSchedule",
    "Schedule",
    "TimedGraph",
    "TimedSchedule",
]

_TEAM = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)

#: An undirected sensing/communication link: both ids hear each other (sij = sji = 1).
#: The leader's id stands for the hand-off vehicle X0, which hears nobody (6.4.6):
#: a link (agent, leader) only sets s_agent,0 = 1.
Edge = tuple[str, str]


class FixedSchedule(BaseModel):
    """One graph for the whole run: S(t) ≡ S(t0)."""

    model_config = _TEAM
    kind: Literal["fixed"] = Field(description="A fixed graph.")
    edges: tuple[Edge, ...] = Field(description="Links [id, id]; the leader's id is X0.")


class TimedGraph(BaseModel):
    """One piece of a piecewise-constant S(t) (6.4.2), in force from ``t``."""

    model_config = _TEAM
    t: float = Field(ge=0, le=1e7, description="Switching time t_k^s (s).")
    edges: tuple[Edge, ...] = Field(description="Links [id, id] from t on.")


class TimedSchedule(BaseModel):
    """Graphs switched at given times; the last one holds forever unless ``period``."""

    model_config = _TEAM
    kind: Literal["timed"] = Field(description="Graphs switched at given times.")
    graphs: tuple[TimedGraph, ...] = Field(
        min_length=1, max_length=1000, description="Graphs by increasing t; the first at t = 0."
    )
    period: float | None = Field(
        default=None,
        gt=0,
        le=1e7,
        description="If given, the sequence repeats every period seconds (longer than the last t).",
    )


class RandomSchedule(BaseModel):
    """A graph drawn at random among ``graphs`` every ``dwell`` seconds (seeded)."""

    model_config = _TEAM
    kind: Literal["random"] = Field(description="Seeded random switching with a dwell time.")
    graphs: tuple[tuple[Edge, ...], ...] = Field(
        min_length=1, max_length=100, description="Candidate graphs (lists of links)."
    )
    dwell: float = Field(gt=0, le=1e7, description="Dwell time (s) between switches.")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="Seed of the draw.")


Schedule = FixedSchedule | TimedSchedule | RandomSchedule


class FormationTeam(BaseModel):
    """The cooperative layer of §6.4: who, where, and who hears whom."""

    model_config = _TEAM
    leader: str = Field(
        min_length=1,
        max_length=64,
        description="Id of the target that is the virtual leader; the team's robots track "
        "it, and in the schedule it is the hand-off vehicle X0 (6.4.6).",
    )
    offsets: dict[str, tuple[float, float]] = Field(
        min_length=1,
        max_length=64,
        description="Desired position d^d_µ (m) of each agent in the leader's frame (6.4.9): "
        "x to the leader's right, y forward (its velocity).",
    )
    schedule: FixedSchedule | TimedSchedule | RandomSchedule = Field(
        discriminator="kind", description="The sensing/communication matrix S(t) (6.4.2)."
    )
    Kc: tuple[tuple[float, ...], ...] = Field(
        default=((1.0, 0.0), (0.0, 1.0)),
        description="Kc of (6.4.3): nonnegative, row stochastic, dim × dim (it mixes the "
        "components of the outputs Yj). The default I lets each coordinate reach its own "
        "consensus.",
    )
    lam: float = Field(
        0.05,
        gt=0,
        le=100,
        description="λ (1/s) of the consensus dynamics Ẋµ = λ(−Xµ + Uµ) (6.4.11).",
    )
    rho_s: float = Field(
        60.0,
        gt=0,
        le=1e5,
        description="Safety distance ρs (m) between agent centres (§6.4.5): the peers' "
        "repulsion is active below it, and slots must be at least ρs apart.",
    )
    c0: float = Field(
        0.0,
        ge=-1e5,
        le=1e5,
        description="X0(t0) = c0·1 (m), the consensus value the hand-off vehicle pins; "
        "0 puts every agent on its slot.",
    )

    def __hash__(self) -> int:  # ``offsets`` is a dict: hash the document
        return hash(self.model_dump_json())

    def __str__(self) -> str:
        return f"{len(self.offsets)} agents behind {self.leader!r}, {self.schedule.kind} graph"


class FormationParams(BaseModel):
    """Gains of (6.3.5) and (6.4.15); see the module doc for the defaults."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    #: The detour side of (6.3.4) is kept per pair while it is within range D; the
    #: consensus states (6.4.11) depend on the team, not on these gains.
    memory_gains: ClassVar[frozenset[str]] = frozenset({"D"})

    ka: float = Field(
        0.04,
        gt=0,
        le=1e4,
        description="Attractive gain ka of Pa = (ka/2)‖qrµ − qgµ‖² (Ch. 4's (4.3.5)), in 1/s².",
    )
    e_max: float = Field(
        50.0,
        gt=0,
        le=1e6,
        description="Tracking error (m) beyond which Pa grows linearly: the pull is at "
        "most ka·e_max (a leader kilometres away does not crush the agent on a wall).",
    )
    zeta: float = Field(
        1.0,
        gt=0,
        le=100,
        description="Damping ratio: ξ = 2·zeta·√ka. zeta = 1 is Lemma 3's one-swing "
        "(critically damped) choice; below 1 the tracking error oscillates.",
    )
    kr: float = Field(
        100.0,
        gt=0,
        le=1e6,
        description="Repulsive gain kr (m²/s²) of the log barrier (4.3.7), for obstacles "
        "and for the other agents (6.4.15).",
    )
    D: float = Field(
        20.0,
        gt=0,
        le=1e5,
        description="Repelling range D (m) of the obstacles: Pr = 0, fd = 0 and η = 0 for "
        "clearance d ≥ D (6.3.3), (6.3.6).",
    )
    kd: float = Field(
        4.0,
        ge=0,
        le=1e4,
        description="Detour gain (m/s²): fd = kd(1 − d/D) inside the repelling range, 0 "
        "outside (6.3.5).",
    )
    keta: float = Field(
        0.002,
        ge=0,
        le=1e3,
        description="η = keta·∇Pr/kr (1/m): zero outside the range, ηᵀ∇Pr/‖∇Pr‖ → ∞ at the "
        "obstacle (6.3.6)–(6.3.7); scales the push by ‖vgµ − voi‖².",
    )
    team: FormationTeam | None = Field(
        default=None,
        description="Filled in from the scenario's top-level formation block; never "
        "written in a robot's controller. None: a single agent tracking its target.",
    )

    @property
    def xi(self) -> float:
        """``ξ = 2ζ√ka`` (Lemma 3 with ``Pa = (ka/2)‖s‖²``: ``∂β/∂s = (ξ/2)I``)."""
        return 2.0 * self.zeta * self.ka**0.5
