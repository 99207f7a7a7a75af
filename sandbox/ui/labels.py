"""Scene labels that do not overlap: a greedy placement in world units, every frame.

viser draws a label at a fixed screen size (12 CSS px an em at font scale 1), so its
box in world units depends on the zoom; we size boxes for the default framing
(:func:`label_em`: the framing of :func:`~sandbox.report.framing.camera_pose` on a
canvas of at least :data:`DESIGN_CANVAS` pixels; zooming in only widens the gaps).
Each label is tried at its previous corner, then at its four corners around its
point, then at growing distances, and takes the first box that meets no box placed
before it; the search ends at a row above every placed box, which is always free,
so no two placed boxes overlap.

:meth:`LabelLayout.track` registers a label (its handle, point, text); the owners
call it every frame with where the label's point is now, and :meth:`LabelLayout.commit`
lays every tracked label out again when one moved or changed: reserved boxes first,
then by rank (stationary points, targets, robots, telemetry markers), so a label of
lower rank never pushes one of higher rank.  A commit writes a handle only when its
placement changed; a frame where nothing moved costs one comparison per label.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

__all__ = ["DESIGN_CANVAS", "Box", "LabelLayout", "Placement", "label_em", "text_width"]

Anchor = Literal["bottom-left", "bottom-right", "top-left", "top-right"]
#: Corner → (x sign, y sign) of the box relative to its anchor point.
_CORNERS: tuple[tuple[Anchor, float, float], ...] = (
    ("bottom-left", 1.0, 1.0),
    ("top-left", 1.0, -1.0),
    ("bottom-right", -1.0, 1.0),
    ("top-right", -1.0, -1.0),
)
_SIGNS: dict[str, tuple[float, float]] = {a: (sx, sy) for a, sx, sy in _CORNERS}
_RINGS = 10
#: The smallest canvas (CSS px) a default framing is laid out for: a 1400 × 840
#: window with the docked panel (384 px) beside it.
DESIGN_CANVAS = (1000, 840)
#: viser's em of a screen-sized label at font scale 1 (CSS px).
_EM_PX = 12.0

Box = tuple[float, float, float, float]  # x0, y0, x1, y1
Key = tuple[str, Hashable]


@dataclass(frozen=True)
class Placement:
    """Where a label goes: ``offset`` from its point, viser's ``anchor``, its ``box``;
    ``ring``: how far out it went (0: beside its point, -1: the free row above all)."""

    offset: tuple[float, float]
    anchor: Anchor
    box: Box
    ring: int = 0


@dataclass
class _Tracked:
    handle: Any
    point: tuple[float, float]
    text: str
    gap: float
    font_scale: float
    rank: int
    written: tuple[tuple[float, float], str] | None = None


def _overlap(a: Box, b: Box) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def text_width(text: str) -> float:
    """Advance width of ``text`` in em, on the wide side of common sans-serif faces."""
    w = 0.0
    for ch in text:
        if ch in "mwMW@%":
            w += 1.0
        elif ch in "il.,:;'|!·()[] ":
            w += 0.36
        elif ch.isupper():
            w += 0.76
        else:
            w += 0.64
    return w


def label_em(
    bounds: tuple[np.ndarray, np.ndarray], canvas: tuple[int, int] = DESIGN_CANVAS
) -> float:
    """World size of a label's em under the default framing of ``bounds`` on ``canvas``."""
    from sandbox.report.framing import camera_pose

    width, height = canvas
    pose = camera_pose(bounds, width / height)
    dist = float(np.linalg.norm(np.subtract(pose.position, pose.look_at)))
    visible = 2.0 * dist * float(np.tan(pose.fov / 2.0))
    return _EM_PX * visible / height


@dataclass
class LabelLayout:
    """The labels placed in one scene, by group (``"scene"``, ``"points"`` …).

    ``em``: the world size of one em of a label at font scale 1.
    """

    em: float = 1.0
    placed: dict[Key, Placement] = field(default_factory=dict)
    reserved: dict[Key, Placement] = field(default_factory=dict)
    tracked: dict[Key, _Tracked] = field(default_factory=dict)
    dirty: bool = False
    #: Handle writes of the latest commits (a counter for tests and benchmarks).
    writes: int = 0
    #: The lowest rank that changed since the last commit: the labels of lower ranks
    #: keep their placements (they never depend on higher ranks).
    _low: float = float("inf")

    def reset(self, em: float) -> None:
        self.em, self.placed, self.reserved, self.tracked = em, {}, {}, {}
        self.dirty, self._low = False, float("-inf")

    def _changed(self, rank: float) -> None:
        self.dirty, self._low = True, min(self._low, rank)

    def clear(self, group: str) -> None:
        """Forget every label of ``group`` (placed, reserved and tracked)."""
        self.placed = {k: v for k, v in self.placed.items() if k[0] != group}
        if any(k[0] == group for k in self.reserved):
            self.reserved = {k: v for k, v in self.reserved.items() if k[0] != group}
            self._changed(float("-inf"))
        gone = [t.rank for k, t in self.tracked.items() if k[0] == group]
        if gone:
            self.tracked = {k: v for k, v in self.tracked.items() if k[0] != group}
            self._changed(min(gone))

    def size(self, text: str, font_scale: float) -> tuple[float, float]:
        """``(width, height)`` of ``text``'s box: its advance plus padding."""
        em = self.em * font_scale
        return (text_width(text) + 0.8) * em, 1.5 * em

    def place(
        self,
        group: str,
        key: Hashable,
        point: tuple[float, float],
        text: str,
        gap: float,
        font_scale: float = 1.0,
        prefer: Placement | None = None,
    ) -> Placement:
        """The first free box for ``text`` near ``point`` (``gap``: the glyph's half size),
        trying ``prefer``'s corner first when it sat beside its point."""
        self.placed.pop((group, key), None)
        w, h = self.size(text, font_scale)
        others = [o.box for o in self.placed.values()]
        tries = list(_CORNERS)
        if prefer is not None and prefer.ring == 0:
            sx, sy = _SIGNS[prefer.anchor]
            tries.insert(0, (prefer.anchor, sx, sy))
        for ring in range(_RINGS):
            d = gap + ring * 0.75 * h
            for anchor, sx, sy in tries if ring == 0 else _CORNERS:
                p = self._box(point, (sx * d, sy * d), sx, sy, w, h, anchor, ring)
                if not any(_overlap(p.box, o) for o in others):
                    self.placed[(group, key)] = p
                    return p
        # Above every placed box: always free.
        top = max((o[3] for o in others), default=point[1])
        p = self._box(point, (gap, top - point[1] + 0.2 * h), 1.0, 1.0, w, h, "bottom-left", -1)
        self.placed[(group, key)] = p
        return p

    @staticmethod
    def _box(
        point: tuple[float, float],
        offset: tuple[float, float],
        sx: float,
        sy: float,
        w: float,
        h: float,
        anchor: Anchor,
        ring: int = 0,
    ) -> Placement:
        x, y = point[0] + offset[0], point[1] + offset[1]
        xs = (x, x + w) if sx > 0 else (x - w, x)
        ys = (y, y + h) if sy > 0 else (y - h, y)
        return Placement(offset, anchor, (xs[0], ys[0], xs[1], ys[1]), ring)

    def reserve(self, group: str, key: Hashable, box: Box) -> None:
        """Keep ``box`` free for a label placed by hand (the scale bar's, a caption)."""
        p = Placement((0.0, 0.0), "bottom-left", box)
        self.placed[(group, key)] = self.reserved[(group, key)] = p
        self._changed(float("-inf"))

    # -- tracked labels ------------------------------------------------------------

    def track(
        self,
        group: str,
        key: Hashable,
        handle: Any,
        point: tuple[float, float],
        text: str,
        gap: float,
        font_scale: float,
        rank: int,
    ) -> None:
        """Register label ``handle`` (a child of its point's node) or update where its
        point is and what it reads; the next :meth:`commit` lays it out if it changed."""
        t = self.tracked.get((group, key))
        if t is None or t.handle is not handle:
            self.tracked[(group, key)] = _Tracked(handle, point, text, gap, font_scale, rank)
            self._changed(min(rank, t.rank) if t is not None else rank)
        elif t.point != point or t.text != text:
            t.point, t.text = point, text
            self._changed(rank)

    def untrack(self, group: str, key: Hashable) -> None:
        """Stop laying out a label (hidden or removed)."""
        t = self.tracked.pop((group, key), None)
        if t is not None:
            self.placed.pop((group, key), None)
            self._changed(t.rank)

    def commit(self) -> int:
        """Lay the tracked labels out again if one changed; the handles written."""
        if not self.dirty:
            return 0
        low, self.dirty, self._low = self._low, False, float("inf")
        old = self.placed
        self.placed = dict(self.reserved)
        writes = 0
        order = sorted(self.tracked.items(), key=lambda kv: kv[1].rank)
        for (group, key), t in order:
            prev = old.get((group, key))
            if t.rank < low and prev is not None:  # nothing at or below its rank changed
                self.placed[(group, key)] = prev
                continue
            p = self.place(group, key, t.point, t.text, t.gap, t.font_scale, prev)
            if t.written != (p.offset, p.anchor):
                t.written = (p.offset, p.anchor)
                t.handle.position = (p.offset[0], p.offset[1], 0.0)
                if t.handle.anchor != p.anchor:
                    t.handle.anchor = p.anchor
                writes += 1
        self.writes += writes
        return writes

    def overlaps(self) -> list[tuple[Hashable, Hashable]]:
        """Pairs of placed labels whose boxes meet (empty by construction)."""
        items = list(self.placed.items())
        return [
            (a, b)
            for i, (a, pa) in enumerate(items)
            for b, pb in items[i + 1 :]
            if _overlap(pa.box, pb.box)
        ]
