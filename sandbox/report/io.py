"""What the command line and the browser's analysis share when they run work on
user numbers: its errors, its JSON, its progress line and a memory ceiling.

- :class:`UsageError`: bad input, exit code 2 at the command line, one message line.
- :class:`Progress`: a one-line progress bar with an estimate of the time left,
  on stderr, only when stderr is a terminal.
- :func:`strict_dumps`: JSON that never holds ``NaN`` or ``Infinity``.
- :func:`where` and :func:`describe`: the innermost frame of an exception, and the
  exception in one line, for messages.
- :func:`memory_ceiling`: caps the address space (Linux) so that an allocation
  too large for this machine fails with ``MemoryError`` instead of swapping.

Importing this module is cheap: it imports nothing beyond the standard library.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
import time
import traceback
from collections.abc import Iterator
from pathlib import Path
from typing import Any, TextIO

__all__ = [
    "Progress",
    "UsageError",
    "describe",
    "finite",
    "memory_ceiling",
    "strict_dumps",
    "where",
]


class UsageError(Exception):
    """Bad input on the command line; exit code 2."""


def finite(x: Any) -> Any:
    """``x`` with every non-finite float replaced by ``None`` (containers copied)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [finite(v) for v in x]
    return x


def strict_dumps(doc: Any, **kwargs: Any) -> str:
    """``json.dumps`` with ``allow_nan=False`` after :func:`finite`: always valid JSON."""
    return json.dumps(finite(doc), allow_nan=False, **kwargs)


def where(exc: BaseException) -> str:
    """``"file.py:72 in func"`` of the innermost frame of ``exc``'s traceback."""
    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return "unknown location"
    last = frames[-1]
    return f"{Path(last.filename).name}:{last.lineno} in {last.name}"


def describe(exc: BaseException) -> str:
    """``"ZeroDivisionError: float division by zero (conditions.py:72 in f)"``."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if len(text) > 200:
        text = text[:200] + "…"
    name = type(exc).__name__
    return f"{name}: {text} ({where(exc)})" if text else f"{name} ({where(exc)})"


def _available_memory() -> int | None:
    """``MemAvailable`` in bytes (Linux), else ``None``."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _address_space() -> int | None:
    """This process's current virtual size in bytes (Linux), else ``None``."""
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


@contextlib.contextmanager
def memory_ceiling(fraction: float = 0.8) -> Iterator[None]:
    """Cap the address space at its current size plus ``fraction`` of the free memory.

    An array too large for this machine then fails at once with ``MemoryError``
    (which the commands turn into a message) instead of swapping or waking the
    OOM killer.  The soft limit is restored afterwards.  A no-op where
    ``resource`` or ``/proc`` is missing.
    """
    try:
        import resource
    except ImportError:  # pragma: no cover - not Linux
        yield
        return
    free, size = _available_memory(), _address_space()
    if free is None or size is None:
        yield
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    ceiling = size + int(fraction * free)
    if hard != resource.RLIM_INFINITY:
        ceiling = min(ceiling, hard)
    if soft != resource.RLIM_INFINITY:
        ceiling = min(ceiling, soft)
    try:
        resource.setrlimit(resource.RLIMIT_AS, (ceiling, hard))
    except (ValueError, OSError):
        yield
        return
    try:
        yield
    finally:
        with contextlib.suppress(ValueError, OSError):
            resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _clock(seconds: float) -> str:
    """``"42 s"``, ``"3 min 05 s"``, ``"2 h 07 min"``."""
    s = max(0, round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Progress:
    """``label [#####.....]  40%  12 s, about 18 s left`` on ``stream`` (stderr).

    Called with the fraction done; draws only when the stream is a terminal and
    ``enabled``, at most every ``interval`` seconds, and ends the line on
    :meth:`close` (or at 100 %).
    """

    def __init__(
        self,
        label: str,
        *,
        enabled: bool = True,
        stream: TextIO | None = None,
        interval: float = 0.25,
    ) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(enabled and callable(isatty) and isatty())
        self.interval = interval
        self.start = time.monotonic()
        self._last = -math.inf
        self._drawn = False
        self._closed = False

    def line(self, fraction: float, elapsed: float) -> str:
        """The text drawn for ``fraction`` done after ``elapsed`` seconds."""
        fraction = min(max(fraction, 0.0), 1.0)
        width = 30
        filled = int(width * fraction)
        bar = "#" * filled + "." * (width - filled)
        text = f"{self.label} [{bar}] {fraction:4.0%}  {_clock(elapsed)}"
        if 0.0 < fraction < 1.0 and elapsed > 0.5:
            text += f", about {_clock(elapsed * (1.0 - fraction) / fraction)} left"
        return text

    def __call__(self, fraction: float) -> None:
        if not self.enabled or self._closed:
            return
        now = time.monotonic()
        if fraction < 1.0 and now - self._last < self.interval:
            return
        self._last = now
        self.stream.write("\r" + self.line(fraction, now - self.start) + "\x1b[K")
        self.stream.flush()
        self._drawn = True
        if fraction >= 1.0:
            self.close()

    def close(self) -> None:
        """End the progress line (once)."""
        if self._drawn and not self._closed:
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True
