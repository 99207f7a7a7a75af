"""Reading an IR-SIM world YAML back as a scenario (the subset that maps; 2-D).

:func:`from_irsim` turns IR-SIM's ``world``/``robot``/``obstacle`` keys into
scenario data (format v1) plus *notes*, one line per thing that did not map and
was dropped or approximated (see the README's IR-SIM section); the caller
validates the data with :func:`sandbox.scenario.validate_scenario`.  A document
that is not an IR-SIM world at all raises :class:`IrsimError`, whose faults name
the YAML path (``robot[1].state: expected [x, y, theta] numbers``).

The shapes are placed as IR-SIM places them: body-frame geometry turned by the
state's θ and moved to its (x, y).  Without the ``custom.reactive_sandbox``
section written by :func:`sandbox.export.irsim.to_irsim`, robots get the
thesis's default law for their kinematics (``switching``, Ch. 2, for ``omni``;
``polar``, Ch. 5, for ``diff``) with its default gains.
"""

from __future__ import annotations

import math
import re
from typing import Any

import shapely

from sandbox.export.irsim import CUSTOM_KEY, POINT_RADIUS

__all__ = ["IrsimError", "from_irsim", "load_yaml"]

#: IR-SIM kinematics → (robot model kind, default controller kind).
_KINEMATICS = {
    "omni": ("double_integrator", "switching"),
    "omni_angular": ("double_integrator", "switching"),
    "diff": ("unicycle", "polar"),
    "acker": ("unicycle", "polar"),
}
_DIFF_MODELS = ("unicycle", "dynamic_unicycle", "differential_drive")


class IrsimError(ValueError):
    """Not a usable IR-SIM world; ``faults`` are ``"<yaml.path>: <message>"`` lines."""

    def __init__(self, faults: list[str]) -> None:
        self.faults = faults
        super().__init__("; ".join(faults))


def _mapping(value: Any) -> dict[str, Any]:
    """``value`` if it is a mapping, else ``{}`` (for the optional custom section)."""
    return value if isinstance(value, dict) else {}


def load_yaml(text: str) -> Any:
    """Parse YAML ``text`` safely; a syntax error becomes :class:`IrsimError`."""
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise IrsimError([f"{where}not valid YAML ({problem})"]) from None


def _numbers(
    value: Any, path: str, n: int, default: list[float] | None = None, *, bound: bool = False
) -> list[float]:
    """``value`` as ``n`` finite numbers (shorter lists padded with 0, as IR-SIM does).

    ``bound``: ``.inf`` is allowed (no limit).
    """
    if value is None and default is not None:
        return list(default)
    if not isinstance(value, list | tuple) or not value:
        raise IrsimError([f"{path}: expected a list of numbers, got {value!r}"])
    out = []
    for i, v in enumerate(list(value)[:n]):
        number = not isinstance(v, bool) and isinstance(v, int | float)
        if not number or not (math.isfinite(v) or (bound and v == math.inf)):
            raise IrsimError([f"{path}[{i}]: expected a finite number, got {v!r}"])
        out.append(float(v))
    return out + [0.0] * (n - len(out))


def _positive(value: Any, path: str, default: float) -> float:
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise IrsimError([f"{path}: expected a number > 0, got {value!r}"])
    return float(value)


def _pose(state: list[float], x: float, y: float) -> tuple[float, float]:
    """Body-frame point (x, y) in the world, for the state [px, py, θ]."""
    c, s = math.cos(state[2]), math.sin(state[2])
    return (state[0] + c * x - s * y, state[1] + s * x + c * y)


def _pick(value: Any, i: int, nested: bool) -> Any:
    """Object ``i``'s entry of a per-group value (IR-SIM repeats the last one)."""
    if isinstance(value, list) and value and (not nested or isinstance(value[0], list)):
        return value[min(i, len(value) - 1)]
    return value


def _objects(section: Any, role: str, notes: list[str]) -> list[tuple[str, dict[str, Any]]]:
    """Every object of a ``robot``/``obstacle`` section, groups (``number``) expanded."""
    if section is None:
        return []
    groups = [section] if isinstance(section, dict) else section
    if not isinstance(groups, list):
        raise IrsimError([f"{role}: expected a list of objects, got {type(section).__name__}"])
    out: list[tuple[str, dict[str, Any]]] = []
    for g, group in enumerate(groups):
        path = f"{role}[{g}]"
        if not isinstance(group, dict):
            raise IrsimError([f"{path}: expected a mapping, got {group!r}"])
        number = group.get("number", 1)
        if isinstance(number, bool) or not isinstance(number, int) or number < 0:
            raise IrsimError([f"{path}.number: expected a whole number ≥ 0, got {number!r}"])
        dist = group.get("distribution") or {"name": "manual"}
        if isinstance(dist, dict) and dist.get("name", "manual") != "manual":
            notes.append(
                f"{path}: distribution {dist.get('name')!r} is random or generated; skipped"
            )
            continue
        for i in range(number):
            obj = {k: v for k, v in group.items() if k not in ("number", "distribution")}
            for key in ("state", "goal", "velocity"):
                if key in obj:
                    obj[key] = _pick(obj[key], i, nested=True)
            for key in ("shape", "kinematics", "name"):
                if key in obj:
                    obj[key] = _pick(obj[key], i, nested=False)
            out.append((path if number == 1 else f"{path}#{i}", obj))
    return out


def _name(obj: dict[str, Any], path: str, fallback: str, taken: set[str]) -> str:
    name = obj.get("name")
    text = str(name) if isinstance(name, str | int) and str(name) else fallback
    if text in taken:
        raise IrsimError([f"{path}.name: duplicate name {text!r}"])
    taken.add(text)
    return text


def _obstacle(path: str, obj: dict[str, Any], oid: str, notes: list[str]) -> dict[str, Any] | None:
    shape = obj.get("shape") or {"name": "circle", "radius": 1.0}
    if not isinstance(shape, dict):
        raise IrsimError([f"{path}.shape: expected a mapping with a name, got {shape!r}"])
    kind = shape.get("name", "circle")
    state = _numbers(obj.get("state"), f"{path}.state", 3, default=[1.0, 1.0, 0.0])
    if shape.get("random_shape"):
        notes.append(f"{path}: a random shape; skipped")
        return None
    if kind == "circle":
        r = _positive(shape.get("radius"), f"{path}.shape.radius", 0.2)
        cx, cy = _numbers(shape.get("center"), f"{path}.shape.center", 2, default=[0.0, 0.0])
        return {"id": oid, "shape": "circle", "center": list(_pose(state, cx, cy)), "radius": r}
    if kind == "rectangle":
        length = _positive(shape.get("length"), f"{path}.shape.length", 1.0)
        width = _positive(shape.get("width"), f"{path}.shape.width", 1.0)
        if shape.get("wheelbase") is not None:
            notes.append(f"{path}.shape.wheelbase: ignored (the rectangle is centred on its state)")
        return {
            "id": oid,
            "shape": "rectangle",
            "center": state[:2],
            "size": [length, width],
            "angle": state[2],
        }
    if kind == "polygon":
        raw = shape.get("vertices")
        if not isinstance(raw, list) or len(raw) < 3:
            raise IrsimError([f"{path}.shape.vertices: expected at least 3 [x, y] vertices"])
        vertices = [
            list(_pose(state, *_numbers(v, f"{path}.shape.vertices[{j}]", 2)))
            for j, v in enumerate(raw)
        ]
        return {"id": oid, "shape": "polygon", "vertices": vertices}
    notes.append(f"{path}: shape {kind!r} has no scenario counterpart; skipped")
    return None


def _robot_radius(path: str, obj: dict[str, Any], notes: list[str]) -> float:
    shape = obj.get("shape") or {"name": "circle", "radius": 1.0}
    if not isinstance(shape, dict):
        raise IrsimError([f"{path}.shape: expected a mapping with a name, got {shape!r}"])
    if shape.get("name", "circle") == "circle":
        r = shape.get("radius", 0.2)
        if isinstance(r, bool) or not isinstance(r, int | float) or not r >= 0:
            raise IrsimError([f"{path}.shape.radius: expected a number ≥ 0, got {r!r}"])
        return float(r)
    geometry = _obstacle(path, {"shape": shape, "state": [0.0, 0.0, 0.0]}, "robot", notes)
    if geometry is None:
        return 0.0
    if geometry["shape"] == "rectangle":
        w, h = geometry["size"]
        poly = shapely.box(-w / 2, -h / 2, w / 2, h / 2)
    else:
        poly = shapely.Polygon(geometry["vertices"])
    r = float(shapely.minimum_bounding_radius(poly))
    notes.append(f"{path}.shape: a {shape.get('name')} robot becomes a disc of radius {r:.4g}")
    return r


def _robot(
    path: str, obj: dict[str, Any], rid: str, custom: dict[str, Any], notes: list[str]
) -> tuple[dict[str, Any], list[float], float | None]:
    """The robot's scenario entry (without ``target``), its goal and goal threshold."""
    kin = obj.get("kinematics") or {}
    kname = kin.get("name") if isinstance(kin, dict) else kin
    if kname not in _KINEMATICS:
        notes.append(f"{path}.kinematics: {kname!r} is not diff/omni; taken as omni")
        kname = "omni"
    if kname in ("acker", "omni_angular"):
        notes.append(f"{path}.kinematics: {kname!r} is approximated by {_KINEMATICS[kname][0]}")
    kind, law = _KINEMATICS[kname]
    state = _numbers(obj.get("state"), f"{path}.state", 3, default=[1.0, 1.0, 0.0])
    velocity = _numbers(obj.get("velocity"), f"{path}.velocity", 2, default=[0.0, 0.0])
    vmax = obj.get("vel_max")
    bounds = _numbers(vmax, f"{path}.vel_max", 2, bound=True) if vmax is not None else None
    goal = obj.get("goal")
    if isinstance(goal, list) and goal and isinstance(goal[0], list):
        if len(goal) > 1:
            notes.append(f"{path}.goal: {len(goal)} goals in a row; the last is the target")
        goal = goal[-1]
    goal_xy = _numbers(goal, f"{path}.goal", 2, default=[1.0, 9.0])
    mine = _mapping(_mapping(custom.get("robots")).get(rid))
    model = dict(mine["model"]) if isinstance(mine.get("model"), dict) else {}
    same = model.get("kind") == kind or (kind == "unicycle" and model.get("kind") in _DIFF_MODELS)
    if not same:
        model = {"kind": kind}
    radius = _robot_radius(path, obj, notes)
    point = same and model.get("radius") == 0 and radius == POINT_RADIUS
    model["radius"] = 0.0 if point else radius  # the stand-in disc of a point robot
    # A finite vel_max is the bound; .inf leaves the model's own (or its default).
    if bounds is not None and math.isfinite(bounds[0]):
        model["max_speed"] = bounds[0]
    if bounds is not None and math.isfinite(bounds[1]) and kind == "unicycle":
        model["max_turn_rate"] = bounds[1]  # every diff-type model has a turn-rate bound
    if kind == "double_integrator":
        c, s = math.cos(state[2]), math.sin(state[2])
        vx, vy = c * velocity[0] - s * velocity[1], s * velocity[0] + c * velocity[1]
        start: dict[str, Any] = {"position": state[:2], "velocity": [vx, vy]}
    else:
        start = {"position": state[:2], "heading": state[2], "speed": velocity[0]}
    controller = (
        mine.get("controller") if same and isinstance(mine.get("controller"), dict) else None
    )
    behavior = obj.get("behavior")
    if behavior and controller is None:
        name = behavior.get("name") if isinstance(behavior, dict) else behavior
        notes.append(f"{path}.behavior: {name!r} is replaced by the {law} controller")
    entry = {"id": rid, "model": model, "start": start, "controller": controller or {"kind": law}}
    threshold = obj.get("goal_threshold")
    tol = float(threshold) if isinstance(threshold, int | float) and threshold > 0 else None
    return entry, goal_xy, tol


def _scenario_name(custom: dict[str, Any], world: dict[str, Any], fallback: str) -> str:
    for text in (custom.get("name"), world.get("name"), fallback):
        if isinstance(text, str):
            name = re.sub(r"[^a-z0-9_-]+", "-", text.lower()).strip("-")[:64]
            if name and name != "world":
                return name
    return "irsim-world"


def from_irsim(doc: Any, fallback_name: str = "irsim-world") -> tuple[dict[str, Any], list[str]]:
    """Scenario data (format v1, not yet validated) for the IR-SIM world ``doc``, and notes."""
    if isinstance(doc, dict) and isinstance(doc.get("irsim"), dict):
        doc = doc["irsim"]  # a combined configuration for several simulators
    if not isinstance(doc, dict):
        raise IrsimError([f"$: expected an IR-SIM world (a mapping), got {type(doc).__name__}"])
    notes: list[str] = []
    world = doc.get("world") or {}
    if not isinstance(world, dict):
        raise IrsimError([f"world: expected a mapping, got {world!r}"])
    raw_custom = doc.get("custom") or {}
    custom = raw_custom.get(CUSTOM_KEY) if isinstance(raw_custom, dict) else None
    custom = custom if isinstance(custom, dict) else {}
    width = _positive(world.get("width"), "world.width", 10.0)
    height = _positive(world.get("height"), "world.height", 10.0)
    ox, oy = _numbers(world.get("offset"), "world.offset", 2, default=[0.0, 0.0])
    dt = _positive(world.get("step_time"), "world.step_time", 0.1)
    if world.get("obstacle_map") is not None:
        notes.append("world.obstacle_map: a grid map has no scenario counterpart; skipped")
    taken: set[str] = set()
    robots, goals, tolerances = [], [], []
    for k, (path, obj) in enumerate(_objects(doc.get("robot"), "robot", notes)):
        rid = _name(obj, path, f"robot_{k}", taken)
        entry, goal, tol = _robot(path, obj, rid, custom, notes)
        robots.append(entry)
        goals.append(goal)
        tolerances.append(tol)
    extras = _mapping(custom.get("obstacles"))
    obstacles = []
    for k, (path, obj) in enumerate(_objects(doc.get("obstacle"), "obstacle", notes)):
        oid = _name(obj, path, f"obstacle_{k}", taken)
        ob = _obstacle(path, obj, oid, notes)
        if ob is None:
            continue
        extra = _mapping(extras.get(oid))
        if "motion" in extra:
            ob["motion"] = extra["motion"]
        elif obj.get("behavior") or (obj.get("static") is False and obj.get("velocity")):
            notes.append(f"{path}: its behaviour or velocity does not map; it stands still")
        if ob["shape"] == "polygon" and "rf" in extra:
            ob["rf"] = extra["rf"]
        obstacles.append(ob)
    targets = _targets(robots, goals, custom)
    sim = dict(custom["sim"]) if isinstance(custom.get("sim"), dict) else {}
    sim["dt"] = dt
    tol = next((t for t in tolerances if t is not None), None)
    if tol is not None:
        sim["goal_tolerance"] = tol
        if any(t is not None and t != tol for t in tolerances):
            notes.append(f"robot[*].goal_threshold: they differ; the first, {tol:g}, is used")
    data: dict[str, Any] = {
        "version": 1,
        "name": _scenario_name(custom, world, fallback_name),
        "dimension": 2,
        "bounds": {"min": [ox, oy], "max": [ox + width, oy + height]},
        "obstacles": obstacles,
        "targets": targets,
        "robots": robots,
        "sim": sim,
    }
    for key in ("title", "description", "formation", "view"):
        if custom.get(key) is not None:
            data[key] = custom[key]
    return data, notes


def _targets(
    robots: list[dict[str, Any]], goals: list[list[float]], custom: dict[str, Any]
) -> list[dict[str, Any]]:
    """One target per robot goal; robots that the custom section says share one do."""
    mine = _mapping(custom.get("robots"))
    motions = _mapping(custom.get("targets"))
    targets: dict[str, dict[str, Any]] = {}
    for k, (robot, goal) in enumerate(zip(robots, goals, strict=True)):
        entry = _mapping(mine.get(robot["id"]))
        tid = entry.get("target") if isinstance(entry.get("target"), str) else None
        if tid is None:
            tid = "goal" if len(robots) == 1 else f"goal_{robot['id']}"
        if tid not in targets:
            target: dict[str, Any] = {"id": tid, "position": list(goal)}
            extra = _mapping(motions.get(tid))
            if isinstance(extra.get("motion"), dict):
                target["motion"] = extra["motion"]
            targets[tid] = target
        robot["target"] = tid
        robots[k] = {key: robot[key] for key in ("id", "model", "start", "target", "controller")}
    return list(targets.values())
