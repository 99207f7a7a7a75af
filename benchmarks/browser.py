"""Performance of the browser sandbox: ``python -m benchmarks.browser [--json]``.

- :func:`~sandbox.report.field_bench.bench_field`: field + level curves of the three potentials for a 200×200
  grid with 10 polygon obstacles (median ms; target ≤ 30 ms).
- :func:`bench_session`: a served session (default ``ch2_escape_2d`` at 10×) with
  every overlay on, watched by headless Chromium (Playwright +
  ``/usr/bin/chromium``): frames/s, achieved speed (goal ≥ 9×), the UI's time
  per frame outside ``Simulation.step`` beside the engine's time per step, the
  bytes the websocket carries (first page, per frame, per field update; counted
  by :mod:`sandbox.ui.wire`), and drag latency, the time from a move command
  (what a drag callback enqueues) to the published frame that shows it, over 20
  drags (median / max ms; goal ≤ 150 ms).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from sandbox.report.field_bench import bench_field

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "bench_session"]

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


def _watch(app: object, page: object, timeout: float = 90.0) -> object:
    """The session behind the page once its panel is on screen."""
    deadline = time.time() + timeout
    while not app.session_list() and time.time() < deadline:  # type: ignore[attr-defined]
        time.sleep(0.05)
    session = app.session_list()[0]  # type: ignore[attr-defined]
    session.ready.wait(timeout)
    page.get_by_text("Play", exact=True).wait_for(timeout=timeout * 1000)  # type: ignore[attr-defined]
    return session


def bench_session(
    scenario: str | None = "ch2_escape_2d",
    *,
    speed: float = 10.0,
    seconds: float = 6.0,
    drags: int = 20,
    port: int = 8765,
) -> dict[str, float]:
    """A served session watched by headless Chromium, every overlay on (but the basin
    map, a background batch simulation that would compete with the engine).

    Figures: published frames/s and achieved speed at ``speed``×; the UI's wall
    time per frame outside ``Simulation.step`` and the engine's time per step
    (so each part is judged on its own); bytes through the websocket for the
    first page, per published frame while playing, and per field update (an
    obstacle drag while paused, idle traffic subtracted); drag latency from
    the move command to the published frame that shows it, over ``drags``
    drags 150 ms apart (median / max).
    """
    from playwright.sync_api import sync_playwright

    from sandbox.session import commands as c
    from sandbox.session.state import OVERLAYS
    from sandbox.ui.app import SandboxApp

    if not CHROMIUM.exists():
        raise RuntimeError(f"{CHROMIUM} not found")
    app = SandboxApp(scenario, port=port).start()
    out: dict[str, float] = {}
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1400, "height": 860})
            t_open = time.perf_counter()
            page.goto(app.url)
            session = _watch(app, page)
            out["page_ready_s"] = time.perf_counter() - t_open
            for name in OVERLAYS:  # every per-frame overlay; the basin map is a batch job
                session.put(c.SetOverlay(name, name != "basin"))  # type: ignore[attr-defined]
            time.sleep(2.0)  # overlays drawn, stationary points found
            out["first_page_kbytes"] = session.meter.snapshot().sent_bytes / 1e3  # type: ignore[attr-defined]
            out.update(_playing(session, speed, seconds))
            out.update(_dragging(session, drags))
            browser.close()
    finally:
        app.stop()
    return out


def _playing(session: object, speed: float, seconds: float) -> dict[str, float]:
    from sandbox.session import commands as c

    s: object = session
    state = s.state  # type: ignore[attr-defined]
    s.put(c.SetSpeed(speed))  # type: ignore[attr-defined]
    s.put(c.Play())  # type: ignore[attr-defined]
    time.sleep(1.0)
    wire0, loop0, frames0 = s.meter.snapshot(), s.pacer.stats(), s.frames  # type: ignore[attr-defined]
    sim_t0, t0 = state.sim.t, time.perf_counter()
    time.sleep(seconds)
    wall = time.perf_counter() - t0
    wire = s.meter.snapshot() - wire0  # type: ignore[attr-defined]
    loop = s.pacer.stats() - loop0  # type: ignore[attr-defined]
    frames = s.frames - frames0  # type: ignore[attr-defined]
    achieved = (state.sim.t - sim_t0) / wall
    s.put(c.Pause())  # type: ignore[attr-defined]
    time.sleep(0.5)
    return {
        "speed_set": speed,
        "achieved_speed": achieved,
        "frames_per_s": frames / wall,
        "ui_ms_per_frame": loop.ui_ms_per_frame,
        "ui_share_of_wall": (loop.busy_s - loop.engine_s) / wall,
        "engine_ms_per_step": loop.engine_ms_per_step,
        "engine_share_of_wall": loop.engine_s / wall,
        "bytes_per_frame": wire.sent_bytes / max(1, frames),
        "websocket_kbytes_per_s": wire.sent_bytes / wall / 1e3,
    }


def _dragging(session: object, drags: int) -> dict[str, float]:
    from sandbox.session import commands as c

    s: object = session
    state = s.state  # type: ignore[attr-defined]
    world = state.setup.world
    gap = 0.15
    idle0 = s.meter.snapshot()  # type: ignore[attr-defined]
    time.sleep(gap * drags)
    idle = (s.meter.snapshot() - idle0).sent_bytes  # type: ignore[attr-defined]
    s.latencies.clear()  # type: ignore[attr-defined]
    s.field.curve_latencies.clear()  # type: ignore[attr-defined]
    gen0 = s.field.generation  # type: ignore[attr-defined]
    wire0 = s.meter.snapshot()  # type: ignore[attr-defined]
    if world.obstacles:
        base = np.asarray(world.obstacles[0].shape.reference, dtype=float)
    else:
        base = np.asarray(next(iter(world.targets.values())).position, dtype=float)
    for k in range(drags):
        p = tuple(float(v) for v in base + 0.05 * (k + 1) * np.ones_like(base))
        if world.obstacles:
            s.put(c.MoveObstacle(0, p))  # type: ignore[attr-defined]
        else:
            s.put(c.MoveTarget(next(iter(world.targets)), p))  # type: ignore[attr-defined]
        time.sleep(gap)
    sent = (s.meter.snapshot() - wire0).sent_bytes  # type: ignore[attr-defined]
    updates = max(1, s.field.generation - gen0)  # type: ignore[attr-defined]
    time.sleep(1.0)  # the last field update lands
    lat = [x * 1e3 for x in s.latencies]  # type: ignore[attr-defined]
    curves = [x * 1e3 for x in s.field.curve_latencies]  # type: ignore[attr-defined]
    return {
        "drags": float(drags),
        "field_updates": float(updates),
        "bytes_per_field_update": max(0.0, sent - idle) / updates,
        "drag_latency_median_ms": statistics.median(lat) if lat else float("nan"),
        "drag_latency_max_ms": max(lat) if lat else float("nan"),
        "curves_latency_median_ms": statistics.median(curves) if curves else float("nan"),
        "field_recompute_ms": float(getattr(s.field, "compute_ms", float("nan"))),  # type: ignore[attr-defined]
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.browser")
    parser.add_argument(
        "scenario",
        nargs="?",
        default="ch2_escape_2d",
        help="scenario for the session benchmark (default: ch2_escape_2d)",
    )
    parser.add_argument("--speed", type=float, default=10.0, help="speed multiplier (10)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--no-browser", action="store_true", help="field benchmark only")
    args = parser.parse_args(argv)
    out: dict[str, object] = {"field": bench_field()}
    if not args.no_browser:
        # viser prints its own status lines: keep them off a --json stdout.
        with contextlib.redirect_stdout(sys.stderr):
            try:
                out["session"] = bench_session(args.scenario, speed=args.speed)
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
