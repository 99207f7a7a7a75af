"""The scenario's top-level ``formation`` block (Ch. 6, §6.4): checks and binding.

The block is :class:`~sandbox.core.controllers.formation.params.FormationTeam`
(leader target id, slot offsets per robot in the leader's frame, the schedule of
S(t), Kc, λ, ρs, c0).  It is a backward-compatible part of format v1: scenarios
without it are unchanged.  :func:`check_formation` reports, each at its JSON path,
offsets for unknown robots, agents that do not run the ``formation`` controller or
do not track the leader, a leader that is not a target, a ``team`` written inside
a robot's controller, and the block's own faults
(:func:`~sandbox.core.controllers.formation.graph.schedule_faults`: unknown ids in
links, a schedule that is not sequentially complete, a Kc that is not row
stochastic, slots closer than ρs).  :func:`bound_params` gives an agent's gains
with the team filled in, for the engine.

Both read the scenario through :class:`~sandbox.scenario.view.ScenarioView`:
:mod:`sandbox.scenario.checks` calls :func:`check_formation` from the validation of
:class:`~sandbox.scenario.models.Scenario`, which this module therefore does not import.
"""

from __future__ import annotations

from pydantic import BaseModel

from sandbox.core.controllers.formation import controller as formation_controller
from sandbox.core.controllers.formation.graph import schedule_faults
from sandbox.scenario.faults import Fault
from sandbox.scenario.parts import Robot
from sandbox.scenario.view import ScenarioView

__all__ = ["bound_params", "check_formation"]

KIND = formation_controller.SPEC.kind


def check_formation(scenario: ScenarioView) -> list[Fault]:
    """Faults of the ``formation`` block and of the robots it names (see the module doc)."""
    faults: list[Fault] = []
    for i, robot in enumerate(scenario.robots):
        if getattr(robot.controller, "team", None) is not None:
            faults.append(
                Fault(
                    ("robots", i, "controller", "team"),
                    "the team is set by the scenario's top-level formation block, not in a "
                    "robot's controller",
                )
            )
    team = scenario.formation
    if team is None:
        return faults
    if scenario.dimension != 2:
        faults.append(Fault(("formation",), "a formation needs a 2-D scenario"))
    if team.leader not in {t.id for t in scenario.targets}:
        faults.append(Fault(("formation", "leader"), f"no target {team.leader!r}"))
    index = {r.id: i for i, r in enumerate(scenario.robots)}
    for rid in team.offsets:
        if rid not in index:
            faults.append(Fault(("formation", "offsets", rid), f"no robot {rid!r}"))
            continue
        i = index[rid]
        robot = scenario.robots[i]
        if robot.controller.kind != KIND:
            faults.append(
                Fault(
                    ("robots", i, "controller", "kind"),
                    f"robot {rid} is in the formation: its controller must be {KIND!r}",
                )
            )
        if robot.target != team.leader:
            faults.append(
                Fault(
                    ("robots", i, "target"),
                    f"robot {rid} is in the formation: its target must be the leader "
                    f"{team.leader!r}",
                )
            )
    if any(f.loc[:2] == ("formation", "offsets") for f in faults):
        return faults
    for loc, message in schedule_faults(team, scenario.dimension):
        faults.append(Fault(("formation", *loc), message))
    return faults


def bound_params(scenario: ScenarioView, robot: Robot, params: BaseModel) -> BaseModel:
    """``params`` of ``robot`` with the scenario's team filled in when it is an agent."""
    team = scenario.formation
    if team is None or robot.id not in team.offsets or robot.controller.kind != KIND:
        return params
    return params.model_copy(update={"team": team})
