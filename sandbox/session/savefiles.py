"""Saving scenarios from the browser into the work folder, and the dropdown's labels.

A name typed in the browser is never a path: :func:`save_path` accepts only
``[A-Za-z0-9][A-Za-z0-9_-]*`` (an optional ``.json`` is dropped), at most 64
characters, so ``../../x``, ``/etc/x``, ``a b`` or ``x.y`` are refused with a
message, and the file it names is checked to sit directly in the work folder and
not to be a built-in scenario.  :func:`save` writes validated scenario JSON
atomically (a temporary file in the folder, renamed over the target:
:func:`sandbox.sim.trace.atomic_output`).

:func:`scenario_label` gives the *Scenario* dropdown's text: ``Ch. 2 · <title>``
for the built-in ``chN_…`` files (the dropdown is flat, so the chapter leads and
the catalog is sorted by it), ``Other · <title>`` for the rest, ``Saved · <title>
(<file>)`` for files of the work folder; a file without a title (or that cannot
be read) shows its name.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from sandbox.scenario import ScenarioError, validate_scenario
from sandbox.scenario.catalog import scenario_dir
from sandbox.sim.trace import atomic_output

__all__ = [
    "DEFAULT_WORKDIR",
    "MAX_NAME",
    "SaveError",
    "chapter_of",
    "document_bytes",
    "save",
    "save_path",
    "scenario_label",
]

#: ``serve --workdir`` default, relative to the current directory.
DEFAULT_WORKDIR = Path("my-scenarios")
#: Longest name a scenario may be saved under (without ``.json``).
MAX_NAME = 64
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
_CHAPTER = re.compile(r"ch(\d+)[_-]", re.IGNORECASE)


class SaveError(Exception):
    """A save that was refused; the message says why (one line, or the faults)."""

    def __init__(self, message: str, faults: list[str] | None = None) -> None:
        super().__init__(message)
        self.faults = faults or []


def save_path(workdir: Path, name: str) -> Path:
    """The file ``name`` saves to in ``workdir``; ``SaveError`` saying why it cannot be."""
    text = name.strip()
    if text.lower().endswith(".json"):
        text = text[:-5]
    if not text:
        raise SaveError("type a name to save under (letters, digits, - and _)")
    if len(text) > MAX_NAME:
        raise SaveError(f"a name has at most {MAX_NAME} characters (got {len(text)})")
    if not _NAME.fullmatch(text):
        shown = name if len(name) <= 40 else name[:40] + "…"
        raise SaveError(
            f"cannot save as {shown!r}: a name is letters, digits, - and _ only "
            "(no folders, dots, spaces or other characters); the file goes in the work folder"
        )
    folder = workdir.resolve()
    path = folder / f"{text}.json"
    if path.parent != folder:  # cannot happen for a name that matched; kept as a guard
        raise SaveError(f"cannot save as {name!r}: outside the work folder")
    builtin = scenario_dir().resolve()
    if folder == builtin or any(p.name.lower() == path.name.lower() for p in _files(builtin)):
        raise SaveError(f"{path.name} is a built-in scenario; save under another name")
    if path.exists() and not path.is_file():
        raise SaveError(f"cannot save as {path.name}: it exists and is not a file")
    return path


def _files(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.json")) if folder.is_dir() else []


def document_bytes(doc: dict[str, Any]) -> bytes:
    """``doc`` as the bytes of a scenario file (``$schema`` dropped: its path was
    relative to the file's old folder)."""
    out = {k: v for k, v in doc.items() if k != "$schema"}
    return (json.dumps(out, indent=2, ensure_ascii=False, allow_nan=False) + "\n").encode()


def save(workdir: Path, name: str, doc: dict[str, Any]) -> Path:
    """Write ``doc`` as ``name``.json in ``workdir`` (created if missing), atomically.

    The document is validated first (``SaveError`` with the faults if invalid); its
    ``name`` becomes the file's name when that is a valid scenario id.
    """
    path = save_path(workdir, name)
    data = dict(doc)
    stem = path.stem.lower()
    if re.fullmatch(r"[a-z0-9_-]+", stem):
        data["name"] = stem
    try:
        validate_scenario(data, path.name)
    except ScenarioError as e:
        raise SaveError(f"{path.name} not saved: the scenario is invalid", e.faults) from None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_output(path) as fh:
            fh.write(document_bytes(data))
    except OSError as e:
        raise SaveError(f"cannot write {path.name}: {e.strerror or e}") from None
    return path


def chapter_of(path: Path) -> int | None:
    """The thesis chapter a built-in file's name starts with (``ch2_…`` → 2)."""
    m = _CHAPTER.match(path.name)
    return int(m.group(1)) if m else None


def _title(path: Path) -> str | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict):
        return None
    title = data.get("title")
    return title.strip() or None if isinstance(title, str) else None


def scenario_label(path: Path, *, saved: bool = False) -> str:
    """The dropdown text of ``path`` (see the module docstring)."""
    title = _title(path)
    if saved:
        return f"Saved · {title} ({path.name})" if title else f"Saved · {path.name}"
    if title is None:
        return path.name
    chapter = chapter_of(path)
    return f"Ch. {chapter} · {title}" if chapter is not None else f"Other · {title}"
