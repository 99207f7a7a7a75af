"""What the commands of the command line share beyond :mod:`sandbox.report.io`:
their output paths, checked before any work is done (:func:`check_out`), and a quiet
exit after a closed pipe (:func:`silence_stdout`).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterable
from pathlib import Path

from sandbox.report.io import UsageError

__all__ = ["check_out", "silence_stdout"]


def check_out(text: str | None, suffixes: Iterable[str], flag: str = "--out") -> Path | None:
    """The ``--out`` path ``text``, refused (``UsageError``) unless it can be written.

    ``None`` (the flag was not given) passes; ``''`` does not.  The suffix must be
    one of ``suffixes``; the directory must exist and be writable; an existing
    destination must be a writable file.
    """
    if text is None:
        return None
    allowed = tuple(suffixes)
    if not text.strip():
        raise UsageError(f"{flag} must name a file ({', '.join(allowed)}), not an empty string")
    path = Path(text)
    if path.suffix.lower() not in allowed:
        raise UsageError(f"{flag} must end in one of {', '.join(allowed)} (got {path.name!r})")
    if path.is_dir():
        raise UsageError(f"cannot write {path}: it is a directory")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"cannot write {path}: no directory {parent}")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"cannot write {path}: {parent} is not writable")
    if path.exists() and not (path.is_file() and os.access(path, os.W_OK)):
        raise UsageError(f"cannot write {path}: it exists and is not a writable file")
    return path


def silence_stdout() -> None:
    """Point stdout at ``/dev/null`` (after a closed pipe), so exiting stays quiet."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
