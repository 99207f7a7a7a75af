"""Where a served process's memory goes: ``python -m benchmarks.loadtest --trace-memory``.

Three views, each answering a different question about RSS growth:

- :func:`~sandbox.ui.malloc.malloc_stats`: glibc's own books (``mallinfo2``), kept
  with the server's trimming in :mod:`sandbox.ui.malloc`.
- :func:`census`: live objects the garbage collector tracks, by type: sessions,
  viser client handles, scene-node and GUI handles, threads.  A leak of
  per-session objects shows as counts that grow with the sessions opened.
  Take it only while no session runs: ``gc.get_objects()`` hands out tuples
  other threads are still building, and CPython then fails their
  ``tuple(...)`` with ``SystemError: … bad argument to internal function``.
- :class:`MemoryTrace`: :mod:`tracemalloc` snapshots (start, end) and the
  allocations that grew most between them, by source line and by traceback.
"""

from __future__ import annotations

import gc
import threading
import tracemalloc
from collections import Counter
from typing import Any

from sandbox.ui.malloc import malloc_stats, malloc_trim

__all__ = ["WATCHED", "MemoryTrace", "census", "census_growth", "malloc_stats", "malloc_trim"]

#: Type names :func:`census` always reports (per-session objects and threads).
WATCHED = (
    "Session",
    "SessionState",
    "ClientHandle",
    "SceneNodeHandle",
    "GuiInputHandle",
    "ServerConnection",
    "ClientConnection",
    "Thread",
)


def census() -> Counter[str]:
    """Live gc-tracked objects by type name (after a full collection; a watched
    name counts its subclasses too, e.g. every scene-node handle), plus
    ``"threads"``: the threads running."""
    gc.collect()
    counts: Counter[str] = Counter()
    for o in gc.get_objects():
        kind = type(o)
        counts[kind.__name__] += 1
        for base in kind.__mro__[1:]:
            if base.__name__ in WATCHED:
                counts[base.__name__] += 1
    counts["threads"] = threading.active_count()
    return counts


def census_growth(start: Counter[str], end: Counter[str], top: int = 12) -> dict[str, Any]:
    """The watched types' counts at start and end, and the types that grew most."""
    grown = sorted(((end[k] - start[k], k) for k in end), reverse=True)[:top]
    return {
        "watched": {k: [start[k], end[k]] for k in (*WATCHED, "threads")},
        "grew_most": {k: [start[k], end[k]] for d, k in grown if d > 0},
    }


class MemoryTrace:
    """:mod:`tracemalloc` from :meth:`start` (or :meth:`mark`) on; :meth:`mark`
    takes the reference snapshot, :meth:`report` compares the end with it."""

    def __init__(self, frames: int = 6) -> None:
        self.frames = frames
        self.base: tracemalloc.Snapshot | None = None

    def start(self) -> MemoryTrace:
        """Start tracing; allocations from now on are traced (slows the process)."""
        tracemalloc.start(self.frames)
        return self

    def mark(self) -> None:
        """The reference snapshot (starts tracing if :meth:`start` was not called,
        so warm-up runs at full speed)."""
        if not tracemalloc.is_tracing():
            self.start()
        self.base = self._snapshot()

    @staticmethod
    def _snapshot() -> tracemalloc.Snapshot:
        return tracemalloc.take_snapshot().filter_traces(
            [tracemalloc.Filter(False, tracemalloc.__file__)]
        )

    def report(self, top: int = 15) -> dict[str, Any]:
        """Traced MB at the mark and now, the top growth by line and by traceback
        (innermost frames of the sandbox, viser and websockets shown)."""
        assert self.base is not None, "mark() first"
        end = self._snapshot()
        mb = 1024.0 * 1024.0
        by_line = end.compare_to(self.base, "lineno")[:top]
        by_tb = end.compare_to(self.base, "traceback")[:5]
        out = {
            "traced_mb": [
                sum(t.size for t in self.base.traces) / mb,
                sum(t.size for t in end.traces) / mb,
            ],
            "peak_traced_mb": tracemalloc.get_traced_memory()[1] / mb,
            "grew_by_line": [
                {"where": str(s.traceback[-1]), "mb": s.size_diff / mb, "blocks": s.count_diff}
                for s in by_line
            ],
            "grew_by_traceback": [
                {"mb": s.size_diff / mb, "blocks": s.count_diff, "stack": _stack(s.traceback)}
                for s in by_tb
            ],
        }
        tracemalloc.stop()
        return out


def _stack(tb: tracemalloc.Traceback, keep: int = 6) -> list[str]:
    """The frames of ``tb`` worth reading: the project's and its servers' first."""
    frames = [str(f) for f in reversed(tb)]  # innermost first
    mine = [f for f in frames if any(k in f for k in ("sandbox/", "viser/", "websockets/"))]
    return (mine or frames)[:keep]
