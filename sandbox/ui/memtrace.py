"""Where a served process's memory goes: ``python -m sandbox.ui.loadtest --trace-memory``.

Three views, each answering a different question about RSS growth:

- :func:`malloc_stats`: glibc's own books (``mallinfo2``): bytes handed out and
  bytes held free in its arenas.  RSS that grows while ``in_use`` does not is the
  allocator keeping freed memory (arena fragmentation with many threads, see
  ``MALLOC_ARENA_MAX``), not live objects.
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

import ctypes
import gc
import threading
import tracemalloc
from collections import Counter
from typing import Any

__all__ = [
    "MMAP_THRESHOLD",
    "WATCHED",
    "MemoryTrace",
    "census",
    "census_growth",
    "malloc_stats",
    "malloc_trim",
    "pin_mmap_threshold",
]

#: Blocks from this size up get their own mapping, returned to the system on free.
MMAP_THRESHOLD = 128 * 1024
_M_MMAP_THRESHOLD = -3  # mallopt parameter (malloc.h)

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


class _Mallinfo2(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_size_t)
        for name in (
            "arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
            "fsmblks", "uordblks", "fordblks", "keepcost",
        )
    ]  # fmt: skip


def malloc_stats() -> dict[str, float] | None:
    """glibc heap (MB): ``in_use`` (handed out, mmapped blocks included), ``free``
    (held in arenas, not returned to the system), ``arena`` (the arenas' size) and
    ``mapped`` (blocks in their own mappings); ``None`` off glibc."""
    try:
        fn = ctypes.CDLL("libc.so.6").mallinfo2
    except (OSError, AttributeError):
        return None
    fn.restype = _Mallinfo2
    m = fn()
    mb = 1024.0 * 1024.0
    return {
        "in_use_mb": (m.uordblks + m.hblkhd) / mb,
        "free_mb": m.fordblks / mb,
        "arena_mb": m.arena / mb,
        "mapped_mb": m.hblkhd / mb,
    }


def malloc_trim() -> bool:
    """Hand the heap's free pages back to the system (glibc ``malloc_trim(0)``);
    False off glibc.  What RSS drops by is memory that was free, not live."""
    try:
        return bool(ctypes.CDLL("libc.so.6").malloc_trim(0))
    except (OSError, AttributeError):
        return False


def pin_mmap_threshold(size: int = MMAP_THRESHOLD) -> bool:
    """Keep glibc's mmap threshold at ``size`` (``mallopt(M_MMAP_THRESHOLD)``, as
    ``MALLOC_MMAP_THRESHOLD_`` would); False off glibc.

    glibc raises the threshold each time a mapped block is freed (up to 32 MB), after
    which the server's large temporaries (field grids, level sets, frames) come from
    the heap arenas; freed between long-lived small objects they fragment it, and
    the free memory held grew by ≈ 18 MB/min under the load test with the live heap
    flat.  Pinned, they are mapped and unmapped whole.
    """
    try:
        return bool(ctypes.CDLL("libc.so.6").mallopt(_M_MMAP_THRESHOLD, int(size)))
    except (OSError, AttributeError):
        return False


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
