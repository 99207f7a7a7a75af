"""Undo and redo of scenario edits: two bounded stacks of documents.

Every accepted edit pushes the document it replaced (:meth:`History.push`).  Edits
that carry the same non-``None`` *key* one after the other (the same gain typed or
slid, the same field of one obstacle) merge into one step, so undo goes back to
before the whole run of them rather than one keystroke at a time.  At most
:attr:`History.limit` steps are kept (100 by default, the oldest dropped first).
"""

from __future__ import annotations

import collections
from dataclasses import dataclass
from typing import Any

__all__ = ["History", "Step"]

Doc = dict[str, Any]


@dataclass(frozen=True)
class Step:
    """A document to go back (or forward) to, and what the edit was."""

    doc: Doc
    label: str


class History:
    """The undo and redo stacks of one tab (session thread only)."""

    def __init__(self, limit: int = 100) -> None:
        self.limit = limit
        self._undo: collections.deque[Step] = collections.deque(maxlen=limit)
        self._redo: list[Step] = []
        self._key: object | None = None

    def __len__(self) -> int:
        return len(self._undo)

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def undo_label(self) -> str | None:
        return self._undo[-1].label if self._undo else None

    def redo_label(self) -> str | None:
        return self._redo[-1].label if self._redo else None

    def push(self, before: Doc, label: str, key: object | None = None) -> None:
        """Record an accepted edit that replaced ``before`` (clears the redo stack)."""
        self._redo.clear()
        if key is not None and key == self._key and self._undo:
            self._undo[-1] = Step(self._undo[-1].doc, label)  # one step for the run
            return
        self._key = key
        self._undo.append(Step(before, label))

    def undo(self, current: Doc) -> Step | None:
        """The step to go back to (``current`` becomes redoable), or ``None``."""
        if not self._undo:
            return None
        step = self._undo.pop()
        self._redo.append(Step(current, step.label))
        self._key = None
        return step

    def redo(self, current: Doc) -> Step | None:
        """The step to go forward to (``current`` becomes undoable), or ``None``."""
        if not self._redo:
            return None
        step = self._redo.pop()
        self._undo.append(Step(current, step.label))
        self._key = None
        return step

    def clear(self) -> None:
        self._undo.clear()
        self._redo.clear()
        self._key = None
