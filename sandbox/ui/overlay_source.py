"""What the controllers' declared overlays draw, as plain data (no viser).

Every robot's controller spec declares its overlays
(:data:`sandbox.core.controllers.channels.Overlay`); :meth:`OverlaySource.items` turns each
into :class:`Drawable` items for the current step:

- :class:`~sandbox.core.controllers.channels.Marker`: a labelled dot at the point's position;
- :class:`~sandbox.core.controllers.channels.CircleAbout`: a circle of the reported radius
  about a reported point;
- :class:`~sandbox.core.controllers.channels.Links`: the reported line segments;
- :class:`~sandbox.core.controllers.channels.ClearanceRings`: for the selected robot, rings
  about every obstacle at the clearances the spec computes from the robot's gains
  (e.g. the switch boundary and its hysteresis band, Ch. 4 / Ch. 5), drawn in the
  obstacle's frame so that they follow a moving obstacle.

:class:`~sandbox.core.controllers.channels.LevelCurve` needs the field's grid and is drawn by
:mod:`sandbox.ui.fieldview`.  :class:`~sandbox.ui.tracks.TrackView` renders the
items, whatever the controller: a new controller's markers need no UI edit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from sandbox.core.controllers.channels import CircleAbout, ClearanceRings, Links, Marker
from sandbox.core.controllers.registry import ControllerSpec
from sandbox.core.geometry import Shape
from sandbox.core.palette import RGB
from sandbox.core.types import Array, Telemetry
from sandbox.report.style import Scale
from sandbox.session.state import SessionState
from sandbox.ui.meshes import circle_ring, region_outline, xyz

__all__ = ["Drawable", "OverlaySource", "dashed", "scene_label"]

#: Dashes of a dashed ring, as a fraction of the scene's largest side.
_DASH = 1.0 / 150.0


@dataclass(frozen=True)
class Drawable:
    """One node's worth of an overlay.

    Attributes:
        key: the node's path below ``/sandbox/telemetry`` (stable across frames).
        kind: ``"dot"`` (a marker with a label) or ``"lines"`` (line segments).
        color: RGB.
        position: the node's position ``(3,)`` (a dot's centre, the lines' origin).
        points: ``lines``: segments ``(S, 2, 3)`` in the node's frame.
        label: ``dot``: the text beside it.
        slot: ``dot``: its index among its robot's markers (the label layout places
            the label: :mod:`sandbox.ui.labels`).
        thickness: ``lines``: screen pixels.
    """

    key: str
    kind: Literal["dot", "lines"]
    color: RGB
    position: Array
    points: Array | None = None
    label: str = ""
    slot: int = 0
    thickness: float = 1.5


def scene_label(label: str) -> str:
    """A channel's label for the scene: without its equation reference."""
    return label.split(" (", 1)[0]


def dashed(segments: Array, dash: float) -> Array:
    """The segments of an outline in every other stretch of length ``dash`` (m) along
    it: a dashed line (the outline should have segments much shorter than ``dash``)."""
    if len(segments) == 0:
        return segments
    length = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    middle = np.cumsum(length) - 0.5 * length
    return segments[(middle // dash).astype(int) % 2 == 0]


class OverlaySource:
    """Turns the declared overlays into :class:`Drawable` items (session thread).

    Keeps the outlines it has computed, per obstacle shape and reach, so a frame
    only recomputes an outline after an edit.
    """

    def __init__(self) -> None:
        self._outlines: dict[tuple[Shape, float, float], Array] = {}

    def items(self, state: SessionState, scale: Scale) -> list[Drawable]:
        """Every item the current step's overlays draw (absent points are left out)."""
        setup = state.setup
        if setup is None or state.sim is None:
            return []
        flat = setup.world.dim == 2
        out: list[Drawable] = []
        for i, robot in enumerate(setup.robots):
            tel = state.telemetry_of(i)
            if tel is not None:
                out += self._telemetry_items(i, robot.controller, tel[0], tel[1], scale, flat)
        if 0 <= state.robot < len(setup.robots):
            out += self._clearance_items(state, scale, flat)
        return out

    def _telemetry_items(
        self, i: int, spec: ControllerSpec, tel: Telemetry, k: int, scale: Scale, flat: bool
    ) -> list[Drawable]:
        out: list[Drawable] = []
        slot = 0
        for overlay in spec.overlays:
            if isinstance(overlay, Marker):
                ch = spec.channel(overlay.point, "point")
                assert ch is not None  # the spec checks its overlays
                p = ch.value(tel, k)
                if p is not None and np.all(np.isfinite(p)):
                    where = xyz(p, 2.5 * scale.lift if flat else 0.0)
                    out.append(
                        Drawable(
                            f"{i}/{ch.name}",
                            "dot",
                            ch.rgb,
                            where,
                            label=scene_label(ch.label),
                            slot=slot,
                        )
                    )
                slot += 1
            elif isinstance(overlay, CircleAbout):
                centre = spec.channel(overlay.center, "point")
                ring = spec.channel(overlay.radius, "ring")
                assert centre is not None and ring is not None
                p, r = centre.value(tel, k), ring.value(tel, k)
                if p is None or r is None or not (np.all(np.isfinite(p)) and np.isfinite(r)):
                    continue
                where = xyz(p, 2.5 * scale.lift if flat else 0.0)
                out.append(
                    Drawable(
                        f"{i}/circle/{ring.name}",
                        "lines",
                        ring.rgb,
                        where,
                        points=circle_ring(float(r), 0.0, 96),
                    )
                )
            elif isinstance(overlay, Links):
                ch = spec.channel(overlay.segments, "segments")
                assert ch is not None
                segs = ch.value(tel, k)
                if segs is None:
                    continue
                ok = np.all(np.isfinite(segs.reshape(len(segs), -1)), axis=1)
                if not np.any(ok):
                    continue
                z = 2.0 * scale.lift if flat else 0.0
                pts = np.array([[xyz(a, z), xyz(b, z)] for a, b in segs[ok]])
                out.append(
                    Drawable(
                        f"{i}/links/{ch.name}",
                        "lines",
                        ch.rgb,
                        np.zeros(3),
                        points=pts,
                        thickness=2.0,
                    )
                )
        return out

    def _clearance_items(self, state: SessionState, scale: Scale, flat: bool) -> list[Drawable]:
        """The selected robot's :class:`ClearanceRings` about every obstacle."""
        assert state.setup is not None and state.sim is not None
        robot = state.setup.robots[state.robot]
        declared = [o for o in robot.controller.overlays if isinstance(o, ClearanceRings)]
        if not declared:
            return []
        world = state.setup.world
        placed, _, _ = world.shapes_at(state.sim.t)
        radius = state.robot_radius(state.robot)
        z = scale.height * 1.1 if flat else 0.0
        out: list[Drawable] = []
        for n, overlay in enumerate(declared):
            rings = overlay.rings(robot.controller_params)
            for j, obstacle in enumerate(world.obstacles):
                where = xyz(np.asarray(placed[j].reference, dtype=float), 0.0)
                for r, ring in enumerate(rings):
                    # Unsimplified: a ring is sent once, and dashes want even vertices.
                    segs = self._outline(obstacle.shape, radius + ring.clearance, z)
                    out.append(
                        Drawable(
                            f"rings/{n}/{j}/{r}",
                            "lines",
                            overlay.color,
                            where,
                            points=dashed(segs, _DASH * scale.span) if ring.dashed else segs,
                            thickness=1.6,
                        )
                    )
        return out

    def _outline(self, shape: Shape, reach: float, z: float) -> Array:
        key = (shape, float(reach), float(z))
        segs = self._outlines.get(key)
        if segs is None:
            if len(self._outlines) > 512:  # edits leave old shapes behind
                self._outlines.clear()
            segs = region_outline(shape, reach, z)
            self._outlines[key] = segs
        return segs
