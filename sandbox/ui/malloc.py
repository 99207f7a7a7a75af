"""glibc's heap, as the server keeps it lean: ``malloc_trim`` and a pinned mmap threshold.

:func:`malloc_stats` reads glibc's own books (``mallinfo2``): bytes handed out and
bytes held free in its arenas.  RSS that grows while ``in_use`` does not is the
allocator keeping freed memory (arena fragmentation with many threads, see
``MALLOC_ARENA_MAX``), not live objects.  Every function answers False or None off
glibc.
"""

from __future__ import annotations

import ctypes

__all__ = ["MMAP_THRESHOLD", "malloc_stats", "malloc_trim", "pin_mmap_threshold"]

#: Blocks from this size up get their own mapping, returned to the system on free.
MMAP_THRESHOLD = 128 * 1024
_M_MMAP_THRESHOLD = -3  # mallopt parameter (malloc.h)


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
