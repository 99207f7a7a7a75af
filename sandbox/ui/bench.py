"""Performance of the browser sandbox: ``python -m sandbox.ui.bench [--json]``.

- :func:`bench_field`: field + level curves of the three potentials for a 200×200
  grid with 10 polygon obstacles (median ms; target ≤ 30 ms).
- :func:`bench_session`: a served session of the default scenario at 1× with every
  overlay on, watched by headless Chromium (Playwright + ``/usr/bin/chromium``):
  published frames per second (target ≥ 30) and drag latency, the time from a
  move command (what a drag callback enqueues, sent at 20 Hz like viser's drag
  throttle) to the published frame that shows it (median / max ms; target
  ≤ 150 ms).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from sandbox.core.geometry import Polygon
from sandbox.ui.overlays import POTENTIALS, FieldParams, compute_field, level_curves

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "bench_field", "bench_session", "random_polygons"]

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def random_polygons(n: int = 10, *, extent: float = 45.0, seed: int = 0) -> list[Polygon]:
    """``n`` random star-shaped 8-gons (some concave) spread over a square scene."""
    rng = np.random.default_rng(seed)
    out: list[Polygon] = []
    for _ in range(n):
        c = rng.uniform(0.1 * extent, 0.9 * extent, 2)
        ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, 8))
        r = rng.uniform(0.03, 0.07, 8) * extent
        pts = c + np.column_stack([r * np.cos(ang), r * np.sin(ang)])
        out.append(Polygon(tuple(map(tuple, pts))))
    return out


def bench_field(
    n_obstacles: int = 10, resolution: int = 200, repeats: int = 30
) -> dict[str, float]:
    """Median and p90 ms of :func:`compute_field` + level curves of every potential."""
    shapes = tuple(random_polygons(n_obstacles))
    bounds = (np.zeros(2), np.full(2, 45.0))
    params = FieldParams(1.0, 100.0, 1.5, 0.5, (27.5, 28.0))
    times, field_ms = [], []
    segments = 0
    for _ in range(repeats):
        start = time.perf_counter()
        grid = compute_field(shapes, bounds, params, resolution=resolution)
        mid = time.perf_counter()
        segments = sum(level_curves(grid, p).count for p in POTENTIALS)
        end = time.perf_counter()
        times.append((end - start) * 1e3)
        field_ms.append((mid - start) * 1e3)
    return {
        "median_ms": statistics.median(times),
        "p90_ms": float(np.percentile(times, 90)),
        "field_only_median_ms": statistics.median(field_ms),
        "segments": float(segments),
        "grid": float(grid.pa.size),
    }


def bench_session(
    scenario: str | None = None, *, seconds: float = 4.0, port: int = 8765
) -> dict[str, float]:
    """Frames/s and drag latency of a served session watched by headless Chromium."""
    from playwright.sync_api import sync_playwright

    from sandbox.ui import commands as c
    from sandbox.ui.app import SandboxApp
    from sandbox.ui.state import OVERLAYS

    if not CHROMIUM.exists():
        raise RuntimeError(f"{CHROMIUM} not found")
    app = SandboxApp(scenario, port=port).start()
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1400, "height": 860})
            page.goto(app.url)
            deadline = time.time() + 20
            while not app.session_list() and time.time() < deadline:
                time.sleep(0.05)
            session = app.session_list()[0]
            session.ready.wait(20)
            time.sleep(1.5)
            for name in OVERLAYS:
                session.put(c.SetOverlay(name, True))
            session.put(c.Play())
            time.sleep(1.0)
            frames0, t0 = session.frames, time.perf_counter()
            time.sleep(seconds)
            fps = (session.frames - frames0) / (time.perf_counter() - t0)
            # Drag: move the first obstacle (or the goal) in small steps at 20 Hz.
            state = session.state
            assert state.setup is not None
            session.latencies.clear()
            world = state.setup.world
            if world.obstacles:
                base = np.asarray(world.obstacles[0].shape.reference, dtype=float)
            else:
                base = np.asarray(next(iter(world.targets.values())).position, dtype=float)
            for k in range(40):
                p = base + 0.05 * k * np.ones_like(base)
                if world.obstacles:
                    session.put(c.MoveObstacle(0, tuple(p)))
                else:
                    session.put(c.MoveTarget(next(iter(world.targets)), tuple(p)))
                time.sleep(0.05)
            time.sleep(0.3)
            lat = [x * 1e3 for x in session.latencies]
            browser.close()
    finally:
        app.stop()
    return {
        "frames_per_s": fps,
        "drag_latency_median_ms": statistics.median(lat) if lat else float("nan"),
        "drag_latency_max_ms": max(lat) if lat else float("nan"),
        "field_recompute_ms": float(getattr(session.field, "compute_ms", float("nan"))),
        "effective_speed": state.effective_speed,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sandbox.ui.bench")
    parser.add_argument("scenario", nargs="?", help="scenario for the session benchmark")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--no-browser", action="store_true", help="field benchmark only")
    args = parser.parse_args(argv)
    out: dict[str, object] = {"field": bench_field()}
    if not args.no_browser:
        try:
            out["session"] = bench_session(args.scenario)
        except Exception as e:  # report instead of a traceback
            out["session"] = {"error": f"{type(e).__name__}: {e}"}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for section, values in out.items():
            print(f"{section}:")
            assert isinstance(values, dict)
            for k, v in values.items():
                print(f"  {k:26s} {v:.2f}" if isinstance(v, float) else f"  {k:26s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
