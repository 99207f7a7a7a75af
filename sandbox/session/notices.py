"""The messages a session shows as notification toasts (re-exported by :mod:`sandbox.session.state`)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Notice"]


@dataclass(frozen=True)
class Notice:
    """A message for a notification toast."""

    title: str
    body: str
    color: str = "red"
