"""Load and fault test of the served sandbox: ``python -m benchmarks.loadtest [--json]``.

Starts a :class:`~sandbox.ui.app.SandboxApp` on a free loopback port (127.0.0.1
only) and opens ``--sessions`` tabs: ``--pages`` headless Chromium pages
(Playwright + ``/usr/bin/chromium``: real mouse, buttons, dropdown and number
box) and, for the rest, protocol-level websocket clients that send viser's own
GUI and drag messages (eight Chromium pages are too heavy for a 2-core machine);
see :mod:`benchmarks.loadtabs`.  For ``--minutes`` every tab plays/pauses, drags
an obstacle, switches controller and changes a gain, each step ≥ 150 ms after
the last; the protocol clients now and then send malformed input (a non-finite
gain, ``"nan×"``, an unknown controller, bytes that are no message).  Every
``--close-every`` seconds one tab, in turn, is closed mid-drag or mid-run and a
new one of its kind opened: its session must leave
:meth:`~sandbox.ui.app.SandboxApp.session_list` and stop within 20 s.

Every ``--sample`` seconds it records the process's RSS (``VmRSS``, split into
``RssAnon`` and ``RssFile``; the protocol clients and Playwright's Python side
live in this process too), glibc's heap in use and held free, threads, live
sessions vs open tabs, errors and frames.  The summary: errors (count, first
lines; session errors and error lines on stderr), sessions freed vs closed, RSS
start / peak / end and its growth per minute over the second half (a linear fit,
so warm-up is not taken for a leak), frames/s per session, and ``live_objects``:
sessions, viser client and scene-node handles, connections and threads counted
with gc before the first session and after the last one ended (see
:mod:`benchmarks.memtrace`; ``--trace-memory`` adds tracemalloc's view of what
grew).  Exit code 1 on any error or a session not freed, else 0.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import gc
import io
import json
import math
import socket
import sys
import threading
import time
import weakref
from typing import Any

import numpy as np

from benchmarks.browser import CHROMIUM, CHROMIUM_ARGS
from benchmarks.loadtabs import PageTab, Tab, WsTab
from benchmarks.memtrace import MemoryTrace, census, census_growth, malloc_stats, malloc_trim
from sandbox.ui.app import SandboxApp
from sandbox.ui.guard import FRAMES
from sandbox.ui.tab import Session

__all__ = ["main", "rss_mb", "run"]

FREE_S = 20.0  #: a closed tab's session must be gone within this many seconds
OPEN_S = 180.0  #: a new tab must show its panel within this many seconds


def rss_mb(field: str = "VmRSS") -> float:
    """This process's resident set size (MB), from ``/proc/self/status``: ``VmRSS``
    (all), ``RssAnon`` (heap, stacks) or ``RssFile`` (mapped files: shared libraries)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(f"{field}:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class ErrTap:
    """Passes stderr through and keeps the lines that report errors."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.lines: list[str] = []
        self.warnings: list[str] = []

    def write(self, text: str) -> int:
        for ln in text.splitlines():
            if any(w in ln for w in ("Traceback", "] error in ", "Error", "Exception")):
                self.lines.append(ln.strip())
            elif "Warning" in ln:
                self.warnings.append(ln.strip())
        return int(self.inner.write(text))

    def flush(self) -> None:
        self.inner.flush()


def _growth(samples: list[dict[str, Any]]) -> float:
    """RSS growth (MB/min) over the second half of the samples: least-squares slope."""
    half = [s for s in samples if s["t_s"] >= samples[-1]["t_s"] / 2.0]
    if len(half) < 2:
        return math.nan
    t = np.array([s["t_s"] for s in half]) / 60.0
    return float(np.polyfit(t, np.array([s["rss_mb"] for s in half]), 1)[0])


class Slot(threading.Thread):
    """One tab slot: drives its tab's interactions on its own thread (a Chromium slot
    has its own Playwright, which is bound to the thread that starts it) and, when
    the tab is closed, opens a new one of its kind."""

    def __init__(self, kind: str, app: SandboxApp, seed: int, stop: threading.Event) -> None:
        super().__init__(name=f"load-{kind}-{seed}", daemon=True)
        self.kind, self.app, self.stop_ = kind, app, stop
        self.rng = np.random.default_rng(seed)
        self.close_mode: str | None = None  #: set by the driver: "drag" or "run"
        #: Closed tabs' sessions (weak: the test must not keep them alive) and when.
        self.closed: list[tuple[weakref.ref[Session], str, float]] = []
        self.hiccups: list[str] = []  #: the driver's own failures (not the server's)
        self.actions = self.misses = self.opened = 0
        self.how: dict[str, int] = {}  #: tabs closed, by kind and moment
        self.tab: Tab | None = None
        self.up = threading.Event()

    def run(self) -> None:
        pw = browser = None
        try:
            if self.kind == "chromium":
                from playwright.sync_api import sync_playwright

                pw = sync_playwright().start()
                browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
            while not self.stop_.is_set():
                self._tab(browser)
        except Exception as e:
            self.hiccups.append(f"{self.kind}: {type(e).__name__}: {e}".splitlines()[0])
        finally:
            if self.tab is not None and not self.tab.closed:
                self.tab.close()
            if browser is not None:
                browser.close()
            if pw is not None:
                pw.stop()

    def _tab(self, browser: Any) -> None:
        tab = PageTab(self.app, self.rng, browser) if browser else WsTab(self.app, self.rng)
        self.tab, self.opened = tab, self.opened + 1
        self.up.clear()
        deadline = time.time() + OPEN_S
        while not tab.ready():
            if time.time() > deadline:
                raise RuntimeError(f"a {self.kind} tab did not come up in {OPEN_S:.0f} s")
            if self.stop_.wait(0.2):
                return
        self.up.set()
        while not tab.closed and not self.stop_.is_set():
            mode, self.close_mode = self.close_mode, None
            if mode is not None:
                self.how[f"{self.kind} mid-{mode}"] = self.how.get(f"{self.kind} mid-{mode}", 0) + 1
            gen = {"drag": tab.close_mid_drag, "run": tab.close_mid_run}.get(mode or "", tab.step)()
            try:
                for pause in gen:
                    if self.stop_.wait(max(0.1, pause)):
                        break
                self.actions += 1
            except Exception as e:
                self.hiccups.append(f"{self.kind}: {type(e).__name__}: {e}".splitlines()[0])
                if "ConnectionClosed" in type(e).__name__:
                    tab.close()  # the server hung up: a new tab is opened
            self.misses = getattr(tab, "misses", 0)
        if tab.closed and tab.session is not None:
            self.closed.append((weakref.ref(tab.session), tab.session.name, time.time()))


def run(
    *,
    sessions: int = 8,
    pages: int = 2,
    minutes: float = 10.0,
    sample_s: float = 30.0,
    close_every_s: float = 30.0,
    scenario: str | None = None,
    seed: int = 0,
    log: Any = None,
    trace_memory: bool = False,
) -> dict[str, Any]:
    """The load test; returns its summary (see the module docstring)."""
    trace = MemoryTrace() if trace_memory else None
    tap = ErrTap(sys.stderr)
    sys.stderr = tap
    app = SandboxApp(scenario, host="127.0.0.1", port=free_port()).start()
    stop = threading.Event()
    kinds = ["chromium"] * pages + ["protocol"] * (sessions - pages)
    slots = [Slot(k, app, seed + i, stop) for i, k in enumerate(kinds)]
    # Every session by name: its error list, frames and when first seen (no reference
    # to the session itself, so a closed one can be collected).
    seen: dict[str, tuple[collections.deque[str], list[float]]] = {}
    samples: list[dict[str, Any]] = []
    census0 = census()  # before any session: census() must not run beside them
    before = {"rss_mb": rss_mb(), **(malloc_stats() or {})}
    try:
        for slot in slots:
            slot.start()
            slot.up.wait(OPEN_S)
        if trace is not None:
            trace.mark()
        t0 = time.time()
        end = t0 + 60.0 * minutes
        next_sample, next_close, victim = t0, t0 + close_every_s, 0
        while True:
            now = time.time()
            for live in app.session_list():
                seen.setdefault(live.name, (live.errors, [0.0, now]))[1][0] = live.frames
            live = None  # type: ignore[assignment]  # no reference kept between samples
            if now >= next_sample or now >= end:
                heap = malloc_stats() or {}
                samples.append({
                    "t_s": now - t0, "rss_mb": rss_mb(), "sessions": len(app.session_list()),
                    "rss_anon_mb": rss_mb("RssAnon"), "rss_file_mb": rss_mb("RssFile"),
                    "malloc_in_use_mb": heap.get("in_use_mb"),
                    "malloc_free_mb": heap.get("free_mb"),
                    "threads": threading.active_count(),
                    "open_tabs": sum(bool(x.tab and not x.tab.closed) for x in slots),
                    "errors": sum(len(e) for e, _ in seen.values()) + len(tap.lines),
                    "frames": sum(f[0] for _, f in seen.values()),
                })  # fmt: skip
                if log is not None:
                    print(json.dumps(samples[-1]), file=log, flush=True)
                next_sample = now + sample_s
            if now >= end:
                break
            slot = slots[victim % len(slots)]
            if now >= next_close and slot.up.is_set() and slot.close_mode is None:
                slot.close_mode = "drag" if victim % 2 == 0 else "run"  # closes mid-drag/run
                victim, next_close = victim + 1, now + close_every_s
            time.sleep(0.2)
        wall = time.time() - t0
        up = [(s.frames, seen[s.name][1][1]) for s in app.session_list() if s.name in seen]
        fps = [f / (now - t) for f, t in up if now - t > 5]
        stop.set()
        for slot in slots:
            slot.join(60.0)
        closed = [c for slot in slots for c in slot.closed]

        def held() -> list[str]:
            live = {x.name for x in app.session_list()}
            return [n for r, n, _ in closed if n in live or ((x := r()) is not None and x.alive)]

        while held() and time.time() < t0 + wall + FREE_S:
            time.sleep(0.2)
        leaked = held()
        gc.collect()
        collected = sum(r() is None for r, _, _ in closed)
        memory = trace.report() if trace is not None else None
        now = time.time()
        errors = [e.strip().splitlines()[-1] for errs, _ in seen.values() for e in errs]
        errors += tap.lines
    finally:
        stop.set()
        with contextlib.redirect_stdout(io.StringIO()):  # viser says "Server stopped"
            app.stop()
        sys.stderr = tap.inner
    for slot in slots:
        slot.tab = None  # the driver's last tabs hold their sessions
    deadline = time.time() + FREE_S
    while any(t.name.startswith("session-") for t in threading.enumerate()):
        if time.time() > deadline:
            break
        time.sleep(0.2)
    objects = census_growth(census0, census())  # every session has ended
    after = {"rss_mb": rss_mb(), **(malloc_stats() or {})}
    malloc_trim()
    trimmed = {"rss_mb": rss_mb(), **(malloc_stats() or {})}
    rss = [s["rss_mb"] for s in samples]
    hiccups = [h for slot in slots for h in slot.hiccups]
    growth = _growth(samples)
    return {
        "sessions": sessions, "chromium_pages": pages, "protocol_clients": sessions - pages,
        "minutes": wall / 60.0, "tabs_opened": sum(x.opened for x in slots),
        "tabs_closed": len(closed), "closed_how": {k: sum(x.how.get(k, 0) for x in slots) for k in sorted({k for x in slots for k in x.how})}, "sessions_freed": len(closed) - len(leaked),
        "sessions_leaked": len(leaked), "leaked": leaked[:10],
        "closed_sessions_collected": collected,
        "errors": len(errors), "first_errors": errors[:10],
        "malformed_frames_counted": FRAMES.malformed,
        "interactions": {k: sum(x.actions for x in slots if x.kind == k) for k in set(kinds)},
        "page_actions_missed": sum(x.misses for x in slots),
        "driver_hiccups": len(hiccups), "first_hiccups": hiccups[:5],
        "warnings": len(tap.warnings), "first_warnings": tap.warnings[:5],
        "rss_start_mb": rss[0], "rss_peak_mb": max(rss), "rss_end_mb": rss[-1],
        "rss_growth_mb_per_min_second_half": None if math.isnan(growth) else growth,
        "frames_per_s_per_session": {
            "mean": float(np.mean(fps)) if fps else None, "min": min(fps) if fps else None,
        },
        "live_objects": objects,
        "heap_before_sessions": before, "heap_after_sessions": after,
        "heap_after_malloc_trim": trimmed,
        "frames_total": samples[-1]["frames"], "samples": samples,
        **({"memory_trace": memory} if memory is not None else {}),
    }  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.loadtest", description=__doc__)
    p.add_argument("--sessions", type=int, default=8, help="tabs open at once (8)")
    p.add_argument("--pages", type=int, default=2, help="of which Chromium pages (2)")
    p.add_argument("--minutes", type=float, default=10.0, help="duration (10)")
    p.add_argument("--sample", type=float, default=30.0, help="seconds between samples (30)")
    p.add_argument("--close-every", type=float, default=30.0, help="seconds between closes (30)")
    p.add_argument("--scenario", default=None, help="scenario each tab opens (catalog default)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument(
        "--trace-memory", action="store_true",
        help="tracemalloc from the first sample (all tabs up) to the end: what grew, by line and traceback (slows the run)",
    )  # fmt: skip
    a = p.parse_args(argv)
    if a.pages > 0 and not CHROMIUM.exists():
        print(f"error: {CHROMIUM} not found (use --pages 0)", file=sys.stderr)
        return 2
    out = run(
        sessions=a.sessions, pages=min(a.pages, a.sessions), minutes=a.minutes,
        sample_s=a.sample, close_every_s=a.close_every, scenario=a.scenario, seed=a.seed,
        log=sys.stderr, trace_memory=a.trace_memory,
    )  # fmt: skip
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out.items():
            if k != "samples":
                print(f"{k:36s} {v:.2f}" if isinstance(v, float) else f"{k:36s} {v}")
    return 1 if out["errors"] or out["sessions_leaked"] else 0


if __name__ == "__main__":
    sys.exit(main())
