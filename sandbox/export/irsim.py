"""IR-SIM interoperability (2-D): a scenario as IR-SIM's world YAML, and back.

IR-SIM (``pip install ir-sim``) describes a scene with three top-level keys:
``world`` (``width``, ``height``, ``offset``, ``step_time``), ``robot`` and
``obstacle``, lists of objects with a ``state`` ``[x, y, θ]`` and a ``shape``
given in the object's own frame (``circle`` {radius, center}, ``rectangle``
{length along x, width along y}, centred on the state, ``polygon`` {vertices});
robots add ``kinematics`` (``diff``, ``omni``, ``omni_angular``, ``acker``),
``goal`` ``[x, y, θ]``, ``velocity`` and ``vel_max``.

What maps (both ways): the bounds (``offset`` = ``bounds.min``, ``width`` and
``height``), ``sim.dt`` = ``step_time``, circle, rectangle (``angle`` = θ) and
polygon obstacles at their t = 0 pose, each robot's start position, heading,
speed or velocity, radius, speed (and turn-rate) bound and its target's t = 0
position as its ``goal``, ``goal_tolerance`` = ``goal_threshold``.  A point robot
(radius 0) becomes a disc of :data:`POINT_RADIUS`; robots get IR-SIM's ``dash``
behaviour (straight at the goal) so that the world runs there as it is.  Kinematics:
``double_integrator`` ↔ ``omni``; ``unicycle``, ``dynamic_unicycle`` and
``differential_drive`` → ``diff`` → ``unicycle``.

What IR-SIM has no key for (controllers and gains, model parameters beyond the
radius and speed bounds, motions of obstacles and targets, targets shared by
robots, ``rf``, ``duration``, ``formation``, the name and title) is written under
IR-SIM's free ``custom: {reactive_sandbox: …}`` section, which IR-SIM hands back
untouched; :mod:`sandbox.export.irsim_import` reads it when present, and the
IR-SIM keys win wherever both say something.
"""

from __future__ import annotations

import math
from typing import Any

from sandbox.scenario.models import Scenario

__all__ = ["CUSTOM_KEY", "KINEMATICS", "POINT_RADIUS", "dump_yaml", "obstacle_name", "to_irsim"]

#: The key under IR-SIM's ``custom`` section that carries what IR-SIM cannot say.
CUSTOM_KEY = "reactive_sandbox"

#: The disc a point robot (radius 0) becomes: IR-SIM cannot build an empty shape.
POINT_RADIUS = 0.01

#: Robot model kind → IR-SIM kinematics name (export).  Import maps ``diff`` and
#: ``acker`` to ``unicycle``, ``omni`` and ``omni_angular`` to ``double_integrator``.
KINEMATICS = {
    "double_integrator": "omni",
    "unicycle": "diff",
    "dynamic_unicycle": "diff",
    "differential_drive": "diff",
}


def _num(x: float | None) -> float:
    """A YAML number: ``None`` (no bound) becomes ``.inf``."""
    return math.inf if x is None else float(x)


def _obstacle(ob: Any, name: str) -> dict[str, Any]:
    """One obstacle at its t = 0 pose, in IR-SIM's body-frame shapes."""
    entry: dict[str, Any] = {"name": name}
    if ob.shape == "circle":
        entry["shape"] = {"name": "circle", "radius": float(ob.radius)}
        entry["state"] = [float(ob.center[0]), float(ob.center[1]), 0.0]
    elif ob.shape == "rectangle":
        entry["shape"] = {
            "name": "rectangle",
            "length": float(ob.size[0]),
            "width": float(ob.size[1]),
        }
        entry["state"] = [float(ob.center[0]), float(ob.center[1]), float(ob.angle)]
    else:  # polygon: world vertices, identity pose
        entry["shape"] = {
            "name": "polygon",
            "vertices": [[float(x), float(y)] for x, y in ob.vertices],
        }
        entry["state"] = [0.0, 0.0, 0.0]
    entry["static"] = ob.motion.kind == "static"
    return entry


def _robot(robot: Any, goal: tuple[float, ...], tolerance: float) -> dict[str, Any]:
    """One robot: kinematics, circular shape, start state, goal and bounds."""
    model, start = robot.model, robot.start
    kinematics = KINEMATICS[model.kind]
    entry: dict[str, Any] = {
        "name": robot.id,
        "kinematics": {"name": kinematics},
        "shape": {"name": "circle", "radius": float(model.radius) or POINT_RADIUS},
    }
    x, y = (float(c) for c in start.position)
    if kinematics == "omni":
        vx, vy = (float(c) for c in start.velocity)
        entry["state"] = [x, y, 0.0]
        entry["velocity"] = [vx, vy]  # body frame = world frame at θ = 0
        vmax = _num(model.max_speed)
        entry["vel_max"] = [vmax, vmax]
        entry["vel_min"] = [-vmax, -vmax]
    else:
        entry["state"] = [x, y, float(start.heading)]
        entry["velocity"] = [float(start.speed), 0.0]
        vmax, wmax = _num(model.max_speed), _num(getattr(model, "max_turn_rate", None))
        entry["vel_max"] = [vmax, wmax]
        entry["vel_min"] = [-vmax, -wmax]
    entry["goal"] = [float(goal[0]), float(goal[1]), 0.0]
    entry["goal_threshold"] = float(tolerance)
    entry["behavior"] = {"name": "dash"}  # IR-SIM's own: straight at the goal
    entry["plot"] = {"show_trajectory": True, "show_goal": True}
    return entry


def obstacle_name(obstacle_id: str, robot_ids: set[str]) -> str:
    """IR-SIM names are unique over robots and obstacles: a clashing obstacle id is prefixed."""
    return obstacle_id if obstacle_id not in robot_ids else f"obstacle_{obstacle_id}"


def _custom(scenario: Scenario) -> dict[str, Any]:
    """What IR-SIM has no key for, in the scenario format's own words."""
    data = scenario.to_json_data()
    out: dict[str, Any] = {"format": "reactive-sandbox scenario v1", "name": scenario.name}
    for key in ("title", "description", "formation", "view"):
        if key in data:
            out[key] = data[key]
    out["sim"] = data["sim"]
    out["robots"] = {
        r["id"]: {"target": r["target"], "model": r["model"], "controller": r["controller"]}
        for r in data["robots"]
    }
    out["targets"] = {t["id"]: {"motion": t["motion"]} for t in data["targets"]}
    extras: dict[str, Any] = {}
    robot_ids = {r.id for r in scenario.robots}
    for ob in data["obstacles"]:
        kept = {k: v for k, v in ob.items() if k in ("motion", "rf")}
        if kept.get("motion", {}).get("kind") == "static":
            kept.pop("motion")
        if not kept.get("rf"):
            kept.pop("rf", None)
        if kept:
            extras[obstacle_name(ob["id"], robot_ids)] = kept
    if extras:
        out["obstacles"] = extras
    return out


def to_irsim(scenario: Scenario) -> dict[str, Any]:
    """The IR-SIM world of a 2-D ``scenario`` (a plain dict, ready for YAML).

    Raises ``ValueError`` for a 3-D scenario (IR-SIM is planar).
    """
    if scenario.dimension != 2:
        raise ValueError(f"IR-SIM is 2-D; scenario {scenario.name!r} has dimension 3")
    lo, hi = scenario.bounds.min, scenario.bounds.max
    world = {  # no ``name``: IR-SIM names the world after the file (and refuses both)
        "width": float(hi[0] - lo[0]),
        "height": float(hi[1] - lo[1]),
        "offset": [float(lo[0]), float(lo[1])],
        "step_time": float(scenario.sim.dt),
        "sample_time": float(scenario.sim.dt),
        "collision_mode": "stop",
        "control_mode": "auto",
    }
    robot_ids = {r.id for r in scenario.robots}
    obstacles = [_obstacle(ob, obstacle_name(ob.id, robot_ids)) for ob in scenario.obstacles]
    tolerance = scenario.sim.goal_tolerance
    robots = [_robot(r, scenario.target(r.target).position, tolerance) for r in scenario.robots]
    doc: dict[str, Any] = {"world": world, "robot": robots}
    if obstacles:
        doc["obstacle"] = obstacles
    doc["custom"] = {CUSTOM_KEY: _custom(scenario)}
    return doc


def dump_yaml(doc: dict[str, Any], header: str = "") -> str:
    """``doc`` as YAML: block style, leaf lists inline (``state: [1.0, 2.0, 0.0]``)."""
    import yaml

    text = yaml.safe_dump(
        doc, sort_keys=False, default_flow_style=None, allow_unicode=True, width=100
    )
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    return ("\n".join(lines) + "\n" if lines else "") + text
