"""``reactive-sandbox basin SCENARIO --out FILE.{png,json}`` (the README's command line).

``[--controller KIND] [--robot ID] [--grid N] [--duration S]``: the basin map of
:func:`sandbox.sim.batch.basin_map`, as a colour image (one block per start,
legend) or as JSON (grid, labels, counts).  A progress bar with an estimate of
the time left goes to stderr when it is a terminal.  ``--out`` is checked before
any work and written atomically (temporary file + rename).

The local minima that label ``trapped`` starts are found first, under the same
guards as ``analyze`` (exit 2 naming the gains); a run that goes non-finite
exits 1; a grid this machine has no memory for exits 2 naming ``--grid``.
"""

from __future__ import annotations

import argparse
import math
import struct
import sys
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from sandbox.cli.io import check_out
from sandbox.core.analysis.stationary.search import find_stationary_points
from sandbox.core.palette import BASIN_COLORS
from sandbox.core.types import Array
from sandbox.report.analysis import check_field_numbers, gain_paths, guarded
from sandbox.report.io import Progress, describe, memory_ceiling, strict_dumps
from sandbox.report.io import UsageError as _Usage
from sandbox.sim.trace import atomic_output

__all__ = ["COLOURS", "MAX_GRID", "basin", "write_basin_png"]

#: RGB per basin label (:data:`sandbox.core.palette.BASIN_COLORS`, shared with the browser).
COLOURS = BASIN_COLORS
MAX_GRID = 1024


def _usage(message: str) -> Exception:
    return _Usage(message)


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
        with atomic_output(path) as fh:
            fh.write(_png_bytes(np.concatenate([img, legend], axis=0)))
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
    with atomic_output(path) as fh:
        canvas.save(fh, format="PNG")


def _basin_minima(setup: Any, index: int, controller: str | None) -> Array:
    """The local minima of the field of robot ``index`` (as the basin map labels them)."""
    from sandbox.core.controllers import get_controller
    from sandbox.sim.batch import field_for_robot

    robot = setup.robots[index]
    if controller is not None:
        try:
            spec = get_controller(controller)
        except (KeyError, ValueError) as e:
            raise _usage(str(e).strip("'\"")) from None
        from dataclasses import replace

        robot = replace(robot, controller=spec, controller_params=spec.params())
    field, _ = field_for_robot(setup, robot)
    paths = gain_paths(index, robot.controller_params, "--controller" if controller else None)
    check_field_numbers(field, paths)

    def minima() -> Array:
        found = find_stationary_points(field).local_minima
        return np.array([p.position for p in found], dtype=float).reshape(-1, setup.world.dim)

    return guarded("the stationary-point search", field, paths, len(setup.world.obstacles), minima)


def basin(args: argparse.Namespace) -> int:
    """``reactive-sandbox basin``: write the basin map; 0 on success."""
    from sandbox.scenario import load_scenario
    from sandbox.sim.batch import basin_map, robot_index
    from sandbox.sim.engine import SimulationError
    from sandbox.sim.setup import setup_from_scenario

    grid = getattr(args, "grid", None)
    grid = 64 if grid is None else int(grid)
    if not 1 <= grid <= MAX_GRID:
        raise _usage(f"--grid must be between 1 and {MAX_GRID}")
    duration = getattr(args, "duration", None)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise _usage("--duration must be > 0")
    out = check_out(args.out, (".png", ".json"))
    if out is None:
        raise _usage("--out is required: FILE.png or FILE.json")
    scenario = load_scenario(Path(args.scenario))
    setup = setup_from_scenario(scenario, duration=duration)
    if not setup.config.duration / setup.config.dt <= 1e7:
        raise _usage("--duration gives more than 10^7 steps")
    controller = getattr(args, "controller", None)
    try:
        index = robot_index(setup, getattr(args, "robot", None))
    except KeyError as e:
        raise _usage(str(e).strip("'\"")) from None
    minima = _basin_minima(setup, index, controller)
    bar = Progress(f"basin {setup.name}")
    bar(0.0)
    try:
        with memory_ceiling():
            bm = basin_map(
                setup, robot=index, controller=controller, grid=grid, minima=minima, progress=bar
            )
    except (KeyError, ValueError) as e:
        bar.close()
        raise _usage(str(e).strip("'\"")) from None
    except SimulationError as e:
        bar.close()
        print(f"error: {e}", file=sys.stderr)
        return 1
    except MemoryError:
        bar.close()
        raise _usage(
            f"--grid {grid}: {grid * grid} starts among {len(setup.world.obstacles)} obstacles "
            "need more memory than is available; lower --grid"
        ) from None
    except Exception as e:  # a numeric failure inside a controller or model
        bar.close()
        print(f"error: the basin runs failed: {describe(e)}", file=sys.stderr)
        return 1
    bar.close()
    try:
        if out.suffix.lower() == ".json":
            with atomic_output(out) as fh:
                fh.write(strict_dumps(bm.to_json()).encode())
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
