"""Scenario files, format v1: pydantic models, loading with JSON-path faults, building.

Typical use::

    from sandbox.scenario import ScenarioError, build_world, load_scenario

    try:
        scenario = load_scenario("scenarios/ch2-escape-2d.json")
    except ScenarioError as exc:
        print(exc)  # one "<file>: <json.path>: <message>" line per fault
    world = build_world(scenario)
    robot = scenario.robots[0]
    robot.model_params(), robot.start_state(), robot.controller_params()
"""

from sandbox.scenario.build import (
    build_motion,
    build_obstacle,
    build_shape,
    build_target,
    build_world,
)
from sandbox.scenario.faults import Fault
from sandbox.scenario.load import (
    SCHEMA_ID,
    ScenarioError,
    load_scenario,
    parse_scenario,
    scenario_schema,
    validate_scenario,
)
from sandbox.scenario.models import (
    FORMAT_VERSION,
    MAX_STEPS,
    Bounds,
    Obstacle,
    Robot,
    Scenario,
    Sim,
    Target,
)
from sandbox.scenario.viewport import View, view_of

__all__ = [
    "FORMAT_VERSION",
    "MAX_STEPS",
    "SCHEMA_ID",
    "Bounds",
    "Fault",
    "Obstacle",
    "Robot",
    "Scenario",
    "ScenarioError",
    "Sim",
    "Target",
    "View",
    "build_motion",
    "build_obstacle",
    "build_shape",
    "build_target",
    "build_world",
    "load_scenario",
    "parse_scenario",
    "scenario_schema",
    "validate_scenario",
    "view_of",
]
