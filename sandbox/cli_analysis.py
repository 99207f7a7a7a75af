"""``reactive-sandbox analyze`` and ``reactive-sandbox basin`` (CONTRACTS.md).

``analyze SCENARIO [--robot ID] [--json]``: stationary points of the field the
robot sees at ``t = 0`` (its target, radius and the field gains ``k1``, ``k2``,
``D`` of :func:`~sandbox.core.analysis.field.field_gains`; pfm's defaults, said
so, for controllers without them), Theorem 2.2.1's curvature test at each, the
centripetal threshold ``Pc`` and the share of the free space in the region of
attraction ``M`` (Lemma 2.3.3), and the theorem conditions that apply to the
robot's controller and model.  When the goal lies inside a repelling region the
lemma does not apply: ``region_of_attraction`` is ``null`` and
``region_of_attraction_reason`` says why (it is ``null`` otherwise).

``basin SCENARIO --out FILE.{png,json} [--controller KIND] [--robot ID]
[--grid N] [--duration S]``: the basin map of :func:`sandbox.sim.batch.basin_map`,
as a colour image (one block per start, legend) or as JSON (grid, labels, counts).
A progress bar goes to stderr when it is a terminal.
"""

from __future__ import annotations

import argparse
import json
import math
import struct
import sys
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from sandbox.core.analysis.attraction import (
    attraction_obstruction,
    centripetal_threshold,
    region_of_attraction,
)
from sandbox.core.analysis.conditions import ConditionInputs, check_conditions
from sandbox.core.analysis.curvature import curvature_test
from sandbox.core.analysis.field import field_gain_sources
from sandbox.core.analysis.stationary import find_stationary_points
from sandbox.core.types import Array

__all__ = ["analyze", "analyze_setup", "basin", "condition_inputs", "write_basin_png"]

#: RGB per basin label (same order as :data:`sandbox.sim.batch.LABELS`).
COLOURS = {
    "reached": (46, 160, 67),
    "trapped": (214, 39, 40),
    "stalled": (255, 127, 14),
    "collided": (148, 103, 189),
    "timeout": (31, 119, 180),
    "blocked": (60, 60, 60),
}
MAX_GRID = 1024


def _usage(message: str) -> Exception:
    from sandbox.cli import UsageError

    return UsageError(message)


def _num(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def _max_speed(motion_at: Any, p0: Array, duration: float) -> float:
    ts = np.linspace(0.0, max(duration, 0.0), 1001)
    speeds = [float(np.linalg.norm(motion_at(float(t), p0).velocity)) for t in ts]
    return max(speeds) if speeds else 0.0


def condition_inputs(setup: Any, index: int) -> ConditionInputs:
    """:class:`ConditionInputs` for robot ``index`` of an engine setup at ``t = 0``."""
    robot = setup.robots[index]
    world = setup.world
    state = robot.model.observe(robot.model_params, np.asarray(robot.x0, float)[None, :])
    gains = {
        k: v for k, v in robot.controller_params.model_dump().items() if isinstance(v, int | float)
    }
    shapes, _, _ = world.shapes_at(0.0)
    target = world.targets[robot.target]
    duration = float(setup.config.duration)
    vg = (
        0.0
        if target.motion.is_static
        else _max_speed(target.motion.at, np.asarray(target.position, float), duration)
    )
    vo = 0.0
    for o in world.obstacles:
        if not o.motion.is_static:
            vo = max(vo, _max_speed(o.motion.at, o.shape.reference, duration))
    lo, hi = (np.asarray(b, float) for b in world.bounds)
    return ConditionInputs(
        controller=robot.controller.kind,
        gains=gains,
        model_kind=robot.model.kind,
        model=robot.model_params.model_dump(),
        shapes=tuple(shapes),
        bounds=(lo, hi),
        goal=np.asarray(target.at(0.0).position, float),
        start=state.position[0].copy(),
        start_velocity=state.velocity[0].copy(),
        target_speed=vg,
        obstacle_speed=vo,
        params=robot.controller_params,
    )


def analyze_setup(setup: Any, robot: str | None = None) -> dict[str, Any]:
    """The ``analyze --json`` document for one robot of an engine setup."""
    from sandbox.sim.batch import field_for_robot, robot_index

    try:
        idx = robot_index(setup, robot)
    except KeyError as e:
        raise _usage(str(e).strip("'\"")) from None
    r = setup.robots[idx]
    field, defaulted = field_for_robot(setup, r)
    search = find_stationary_points(field)
    points = []
    for p in search.points:
        c = curvature_test(p, field.goal)
        points.append(
            {
                "position": [float(x) for x in p.position],
                "kind": p.kind,
                "eigenvalues": [float(x) for x in p.eigenvalues],
                "potential": float(p.potential),
                "kaq": None if c is None else float(c.kaq),
                "krq": None if c is None else float(c.krq),
                "curvature_test": None if c is None else c.verdict,
                "smooth": p.smooth,
                "clearance": float(p.clearance),
                "obstacles": [setup.world.obstacles[i].id for i in p.active],
            }
        )
    pc = centripetal_threshold(search.points)
    names = [o.id for o in setup.world.obstacles]
    reason = attraction_obstruction(field, names)
    roa: dict[str, Any] | None = None
    if reason is None:
        region = region_of_attraction(field, pc)
        roa = {"fraction_of_free_space": region.fraction, "grid": [len(a) for a in region.axes]}
    conditions = [c.to_json() for c in check_conditions(condition_inputs(setup, idx))]
    return {
        "scenario": setup.name,
        "robot": r.id,
        "controller": r.controller.kind,
        "field": {
            "goal": [float(x) for x in field.goal],
            "k1": field.k1,
            "k2": field.k2,
            "D": field.D,
            "radius": field.radius,
            "gains_from": r.controller.kind,
            "gain_sources": field_gain_sources(r.controller_params),
            "pfm_defaults": list(defaulted),
        },
        "goal_is_global_minimum": search.goal_is_minimum,
        "stationary_points": points,
        "centripetal_threshold": _num(pc),
        "region_of_attraction": roa,
        "region_of_attraction_reason": reason,
        "conditions": conditions,
        "search": {
            "seeds": search.seeds,
            "iterations": search.iterations,
            "wall_time_s": search.wall_time_s,
        },
    }


def _fmt_vec(v: list[float]) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in v) + ")"


def _print_text(doc: dict[str, Any]) -> None:
    f = doc["field"]
    print(f"{doc['scenario']}: robot {doc['robot']} ({doc['controller']})")
    missing = f["pfm_defaults"]
    note = (
        f"  [pfm defaults for {', '.join(missing)}: {doc['controller']} has no such gain]"
        if missing
        else ""
    )
    derived = [f"{k} = {v}" for k, v in f["gain_sources"].items() if v not in (k, "default")]
    if derived:
        note += f"  [{', '.join(derived)}]"
    print(
        f"  field: goal {_fmt_vec(f['goal'])}, k1 = {f['k1']:g}, k2 = {f['k2']:g}, "
        f"D = {f['D']:g}, R = {f['radius']:g}{note}"
    )
    pts = doc["stationary_points"]
    print(f"Stationary points ({len(pts)}, goal excluded):")
    if not pts:
        print("  none")
    for p in pts:
        ev = ", ".join(f"{x:.4f}" for x in p["eigenvalues"])
        line = f"  {p['kind']:<14} at {_fmt_vec(p['position'])}  P = {p['potential']:.4f}  "
        if p["smooth"]:
            line += f"eig(−∇²P) = [{ev}]"
        else:
            line += "kink: P is not differentiable here (a sharp concave corner)"
        if p["curvature_test"] is not None:
            line += (
                f"  Thm 2.2.1: kaq = {p['kaq']:.4f}, krq = {p['krq']:.4f} → {p['curvature_test']}"
            )
        print(line)
    pc = doc["centripetal_threshold"]
    roa = doc["region_of_attraction"]
    pc_text = ": none (no local minimum)" if pc is None else f" = {pc:.4f}"
    if roa is None:
        print(f"Centripetal threshold Pc{pc_text}")
        print(f"Region of attraction: none; {doc['region_of_attraction_reason']}")
    elif pc is None:
        print(f"Centripetal threshold Pc{pc_text}; M = all collision-free states")
    else:
        print(
            f"Centripetal threshold Pc{pc_text}; at rest M = {{P < Pc}} covers "
            f"{roa['fraction_of_free_space']:.1%} of the free space"
        )
    print("Conditions:")
    for c in doc["conditions"]:
        mark = "holds" if c["holds"] else "FAILS"
        print(f"  [{mark}] {c['id']}: {c['statement']}")
        print(f"          {c['detail']}")


def analyze(args: argparse.Namespace) -> int:
    """``reactive-sandbox analyze``; 0 on success (2 via UsageError/ScenarioError)."""
    from sandbox.scenario import load_scenario
    from sandbox.sim.setup import setup_from_scenario

    scenario = load_scenario(Path(args.scenario))
    setup = setup_from_scenario(scenario)
    doc = analyze_setup(setup, getattr(args, "robot", None))
    if getattr(args, "json", False):
        print(json.dumps(doc))
    else:
        _print_text(doc)
    return 0


# -- basin maps --------------------------------------------------------------------


def _png_bytes(rgb: np.ndarray) -> bytes:
    """A PNG (8-bit RGB) of ``rgb`` ``(h, w, 3)`` uint8, with zlib only."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data))
            + kind
            + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
        )

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )


def _basin_pixels(bm: Any, block: int) -> np.ndarray:
    from sandbox.sim.batch import LABELS

    palette = np.array([COLOURS[name] for name in LABELS], dtype=np.uint8)
    img = palette[bm.labels[::-1]]  # top row = largest y
    img = np.repeat(np.repeat(img, block, axis=0), block, axis=1)
    # Local minima as white crosses.
    lo_x, hi_x = bm.xs[0], bm.xs[-1]
    lo_y, hi_y = bm.ys[0], bm.ys[-1]
    ny, nx = bm.labels.shape
    for m in bm.minima:
        fx = 0.5 if nx == 1 else (m[0] - lo_x) / (hi_x - lo_x)
        fy = 0.5 if ny == 1 else (m[1] - lo_y) / (hi_y - lo_y)
        if not (0.0 <= fx <= 1.0 and 0.0 <= fy <= 1.0):
            continue
        cx = round((fx * (nx - 1) + 0.5) * block)
        cy = round(((1.0 - fy) * (ny - 1) + 0.5) * block)
        arm = max(2, block)
        img[max(0, cy - 1) : cy + 1, max(0, cx - arm) : cx + arm] = 255
        img[max(0, cy - arm) : cy + arm, max(0, cx - 1) : cx + 1] = 255
    return img


def write_basin_png(bm: Any, path: Path) -> None:
    """The basin map as a PNG: one block per start, a legend below (Pillow if present)."""
    from sandbox.sim.batch import LABELS

    ny, nx = bm.labels.shape
    block = max(1, 512 // max(nx, ny))
    img = _basin_pixels(bm, block)
    h, w, _ = img.shape
    counts = bm.counts
    try:
        from PIL import Image, ImageDraw
    except ImportError:  # pragma: no cover - Pillow is present where viser is
        # Legend as colour swatches only, one per label, in LABELS order.
        sw = max(8, w // len(LABELS))
        legend = np.full((sw, w, 3), 255, dtype=np.uint8)
        for k, name in enumerate(LABELS):
            legend[2 : sw - 2, k * sw + 2 : (k + 1) * sw - 2] = COLOURS[name]
        path.write_bytes(_png_bytes(np.concatenate([img, legend], axis=0)))
        return
    width = max(w, 360)
    line = 14
    title = (
        f"{bm.scenario} - {bm.controller} - robot {bm.robot} - {nx}x{ny} starts, {bm.duration:g} s"
    )
    canvas = Image.new("RGB", (width, h + line * (len(LABELS) + 2) + 8), "white")
    canvas.paste(Image.fromarray(img), ((width - w) // 2, 0))
    draw = ImageDraw.Draw(canvas)
    y = h + 4
    draw.text((4, y), title, fill=(0, 0, 0))
    y += line + 2
    for name in LABELS:
        draw.rectangle([4, y + 2, 14, y + 12], fill=COLOURS[name])
        draw.text((20, y), f"{name}: {counts[name]}", fill=(0, 0, 0))
        y += line
    draw.text((4, y), "+ local minimum of P", fill=(0, 0, 0))
    canvas.save(path, format="PNG")


def basin(args: argparse.Namespace) -> int:
    """``reactive-sandbox basin``: write the basin map; 0 on success."""
    from sandbox.cli import _progress_bar
    from sandbox.scenario import load_scenario
    from sandbox.sim.batch import basin_map
    from sandbox.sim.engine import SimulationError
    from sandbox.sim.setup import setup_from_scenario

    grid = getattr(args, "grid", None)
    grid = 64 if grid is None else int(grid)
    if not 1 <= grid <= MAX_GRID:
        raise _usage(f"--grid must be between 1 and {MAX_GRID}")
    duration = getattr(args, "duration", None)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise _usage("--duration must be > 0")
    out = Path(args.out)
    suffix = out.suffix.lower()
    if suffix not in (".png", ".json"):
        raise _usage("--out must end in .png or .json")
    scenario = load_scenario(Path(args.scenario))
    setup = setup_from_scenario(scenario, duration=duration)
    if not setup.config.duration / setup.config.dt <= 1e7:
        raise _usage("--duration gives more than 10^7 steps")
    try:
        bm = basin_map(
            setup,
            robot=getattr(args, "robot", None),
            controller=getattr(args, "controller", None),
            grid=grid,
            progress=_progress_bar(f"basin {setup.name}"),
        )
    except (KeyError, ValueError) as e:
        raise _usage(str(e).strip("'\"")) from None
    except SimulationError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    try:
        if suffix == ".json":
            out.write_text(json.dumps(bm.to_json()))
        else:
            write_basin_png(bm, out)
    except OSError as e:
        raise _usage(f"cannot write {out}: {e.strerror or e}") from None
    counts = ", ".join(f"{k} {v}" for k, v in bm.counts.items() if v)
    print(
        f"{out}: {bm.controller}, {grid}×{grid} starts: {counts} "
        f"({bm.robot_steps} robot-steps in {bm.wall_time_s:.2f} s)"
    )
    return 0
