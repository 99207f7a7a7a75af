"""Scene labels that do not overlap: a greedy placement in world units.

viser draws a label at a fixed screen size, so its box in world units depends on
the zoom; we size boxes for the default framing (the bounds' largest side fills
the view, :attr:`~sandbox.report.style.Scale.label_em`).  Each label is tried at its
four corners around its point, then at growing distances, and takes the first
box that meets no box placed before it; the search ends at a row above every
placed box, which is always free, so no two placed boxes overlap.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import Literal

__all__ = ["Box", "LabelLayout", "Placement"]

Anchor = Literal["bottom-left", "bottom-right", "top-left", "top-right"]
#: Corner → (x sign, y sign) of the box relative to its anchor point.
_CORNERS: tuple[tuple[Anchor, float, float], ...] = (
    ("bottom-left", 1.0, 1.0),
    ("top-left", 1.0, -1.0),
    ("bottom-right", -1.0, 1.0),
    ("top-right", -1.0, -1.0),
)

Box = tuple[float, float, float, float]  # x0, y0, x1, y1


@dataclass(frozen=True)
class Placement:
    """Where a label goes: ``offset`` from its point, viser's ``anchor``, its ``box``."""

    offset: tuple[float, float]
    anchor: Anchor
    box: Box


def _overlap(a: Box, b: Box) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@dataclass
class LabelLayout:
    """The labels placed in one scene, by group (``"scene"``, ``"points"`` …).

    ``em``: the world size of one em of a label at font scale 1.
    """

    em: float = 1.0
    placed: dict[tuple[str, Hashable], Placement] = field(default_factory=dict)

    def reset(self, em: float) -> None:
        self.em, self.placed = em, {}

    def clear(self, group: str) -> None:
        self.placed = {k: v for k, v in self.placed.items() if k[0] != group}

    def size(self, text: str, font_scale: float) -> tuple[float, float]:
        """``(width, height)`` of ``text``'s box: 0.62 em a character plus padding."""
        em = self.em * font_scale
        return (0.62 * len(text) + 0.8) * em, 1.5 * em

    def place(
        self,
        group: str,
        key: Hashable,
        point: tuple[float, float],
        text: str,
        gap: float,
        font_scale: float = 1.0,
    ) -> Placement:
        """The first free box for ``text`` near ``point`` (``gap``: the glyph's half size)."""
        self.placed.pop((group, key), None)
        w, h = self.size(text, font_scale)
        others = list(self.placed.values())
        for ring in range(8):
            d = gap + ring * 0.75 * h
            for anchor, sx, sy in _CORNERS:
                p = self._box(point, (sx * d, sy * d), sx, sy, w, h, anchor)
                if not any(_overlap(p.box, o.box) for o in others):
                    self.placed[(group, key)] = p
                    return p
        # Above every placed box: always free.
        top = max((o.box[3] for o in others), default=point[1])
        p = self._box(point, (gap, top - point[1] + 0.2 * h), 1.0, 1.0, w, h, "bottom-left")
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
    ) -> Placement:
        x, y = point[0] + offset[0], point[1] + offset[1]
        xs = (x, x + w) if sx > 0 else (x - w, x)
        ys = (y, y + h) if sy > 0 else (y - h, y)
        return Placement(offset, anchor, (xs[0], ys[0], xs[1], ys[1]))

    def reserve(self, group: str, key: Hashable, box: Box) -> None:
        """Keep ``box`` free for a label placed by hand (the scale bar's)."""
        self.placed[(group, key)] = Placement((0.0, 0.0), "bottom-left", box)

    def overlaps(self) -> list[tuple[Hashable, Hashable]]:
        """Pairs of placed labels whose boxes meet (empty by construction)."""
        items = list(self.placed.items())
        return [
            (a, b)
            for i, (a, pa) in enumerate(items)
            for b, pb in items[i + 1 :]
            if _overlap(pa.box, pb.box)
        ]
