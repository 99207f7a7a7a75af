"""Things that follow the robots: trails and telemetry markers.

Telemetry is drawn generically: whatever overlays a controller's spec declares
(markers at its points, circles about them, its segments, rings about the
obstacles: :mod:`sandbox.core.controllers.channels`) become the items of
:class:`~sandbox.ui.overlay_source.OverlaySource`, one node per item.
Trails are drawn in chunks of 256 points, each sent once when finished; the open
chunk is drawn as 32-point pieces, so a frame re-sends at most 32 segments.
"""

from __future__ import annotations

import numpy as np
import viser

from sandbox.report.style import ROBOT_COLORS, Scale, tint
from sandbox.session.recordings import Trail
from sandbox.session.state import SessionState
from sandbox.ui.labels import LabelLayout
from sandbox.ui.meshes import polyline_segments
from sandbox.ui.overlay_source import Drawable, OverlaySource

__all__ = ["TrackView"]

ROOT = "/sandbox"
_CHUNK = 256
_PIECE = 32
#: Layout rank of the telemetry markers' labels: after the points, targets and robots.
TELEMETRY_RANK = 3


class TrackView:
    """Trail and marker nodes of one tab; only the session loop thread calls it."""

    def __init__(self, scene: viser.SceneApi, layout: LabelLayout | None = None) -> None:
        self.scene = scene
        #: The scene's label layout: a marker's label is laid out with every other.
        self.layout = layout if layout is not None else LabelLayout()
        #: The label of each dot item, by item key.
        self.dot_labels: dict[str, viser.LabelHandle] = {}
        self.scale = Scale(1.0)
        self.dim = 2
        self.source = OverlaySource()
        #: Overlay nodes by item key (``"0/planned_goal"``, ``"rings/0/3/1"``, ...).
        self.nodes: dict[str, viser.IcosphereHandle | viser.LineSegmentsHandle] = {}
        #: The points each line-segment node was last sent.
        self.drawn: dict[str, bytes] = {}
        self._shown: dict[str, bool] = {}
        #: Trail nodes by (robot, chunk size, chunk index) and the point count drawn.
        self.trail_nodes: dict[tuple[int, int, int], viser.LineSegmentsHandle] = {}
        self.trail_drawn: dict[tuple[int, int, int], int] = {}
        self._z = 0.0
        self._reset_rev = -1

    def clear(self, scale: Scale, dim: int) -> None:
        """Forget every node (the scene root was removed) and set the world size."""
        self.scale, self.dim = scale, dim
        self.trail_nodes, self.trail_drawn = {}, {}
        self.nodes, self.drawn, self._shown = {}, {}, {}
        self.dot_labels = {}
        self.layout.clear("telemetry")
        self._reset_rev = -1

    def update(self, state: SessionState) -> None:
        self._update_overlays(state)
        self._update_trails(state)

    def _update_overlays(self, state: SessionState) -> None:
        """Draw the items of the controllers' declared overlays
        (:class:`~sandbox.ui.overlay_source.OverlaySource`), whatever the controller:
        a node per item key, moved or re-pointed only when it changed, hidden when
        its item is absent."""
        items = self.source.items(state, self.scale) if state.overlays["telemetry"] else []
        seen: set[str] = set()
        for item in items:
            seen.add(item.key)
            node = self.nodes.get(item.key)
            node = (node or self._dot(item)) if item.kind == "dot" else self._lines(item, node)
            position = np.asarray(item.position, dtype=float)
            if tuple(node.position) != tuple(position):
                node.position = position
            if not self._shown.get(item.key, False):
                node.visible = True
                self._shown[item.key] = True
            if item.kind == "dot":
                self._track_label(item)
        for key, node in self.nodes.items():
            if key not in seen and self._shown.get(key, False):
                node.visible = False
                self._shown[key] = False
                self.layout.untrack("telemetry", key)

    def _track_label(self, item: Drawable) -> None:
        """Lay the marker's label out with the scene's (its node follows the marker)."""
        label = self.dot_labels[item.key]
        at = (float(item.position[0]), float(item.position[1]))
        gap = self.scale.detail * 0.8
        self.layout.track("telemetry", item.key, label, at, item.label, gap, 0.75, TELEMETRY_RANK)

    def _lines(
        self, item: Drawable, node: viser.IcosphereHandle | viser.LineSegmentsHandle | None
    ) -> viser.IcosphereHandle | viser.LineSegmentsHandle:
        """The line-segment node of ``item``: its points replaced when they changed, the
        node made again when their count changed (its colours have that shape)."""
        assert item.points is not None
        pts = np.asarray(item.points, dtype=np.float32)
        drawn = self.drawn.get(item.key)
        if node is not None and drawn == pts.tobytes():
            return node
        if node is not None and isinstance(node, viser.LineSegmentsHandle):
            if np.asarray(node.points).shape == pts.shape:
                node.points = pts
                self.drawn[item.key] = pts.tobytes()
                return node
            node.remove()
        node = self.scene.add_line_segments(
            f"{ROOT}/telemetry/{item.key}",
            pts,
            item.color,
            thickness=item.thickness,
            thickness_units="screen",
            position=np.asarray(item.position, dtype=float),
        )
        self.nodes[item.key] = node
        self.drawn[item.key] = pts.tobytes()
        self._shown[item.key] = True
        return node

    def _dot(self, item: Drawable) -> viser.IcosphereHandle:
        """A telemetry point marker and its label (placed by the layout each frame)."""
        s = self.scale
        base = f"{ROOT}/telemetry/{item.key}"
        node = self.scene.add_icosphere(
            base,
            radius=s.detail * 0.55,
            color=item.color,
            subdivisions=1,
            flat_shading=True,
            cast_shadow=False,
            position=np.asarray(item.position, dtype=float),
        )
        self.dot_labels[item.key] = self.scene.add_label(
            f"{base}/label", item.label, font_screen_scale=0.75
        )
        self.nodes[item.key] = node
        self._shown[item.key] = True
        return node

    def _update_trails(self, state: SessionState) -> None:
        """Finished chunks of 256 points are sent once; the open one is made of 32-point
        pieces, of which only the last (growing) one is re-sent each frame."""
        if self._reset_rev != state.reset_rev:
            self._reset_rev = state.reset_rev
            for node in self.trail_nodes.values():
                node.remove()
            self.trail_nodes, self.trail_drawn = {}, {}
        show = state.overlays["trails"]
        self._z = 0.5 * self.scale.lift if self.dim == 2 else 0.0
        wanted: set[tuple[int, int, int]] = set()
        for i, trail in enumerate(state.trails):
            if trail.total < 2:
                continue
            color = tint(ROBOT_COLORS[i % len(ROBOT_COLORS)], 0.25)
            open_chunk = (trail.total - 2) // _CHUNK  # the chunk holding the last segment
            for k in range(max(0, trail.first // _CHUNK), open_chunk):
                wanted.add((i, _CHUNK, k))
                self._sync(trail, (i, _CHUNK, k), color, show)
            first_piece = max(open_chunk * _CHUNK, trail.first) // _PIECE
            for j in range(first_piece, (trail.total - 2) // _PIECE + 1):
                wanted.add((i, _PIECE, j))
                self._sync(trail, (i, _PIECE, j), color, show)
        for key in [k for k in self.trail_nodes if k not in wanted]:
            self.trail_nodes.pop(key).remove()
            self.trail_drawn.pop(key, None)
        for node in self.trail_nodes.values():
            node.visible = show

    def _sync(self, trail: Trail, key: tuple[int, int, int], color: tuple, show: bool) -> None:
        """Draw points ``[k·size, (k+1)·size]`` of ``trail`` unless already drawn so."""
        i, size, k = key
        stop = min(trail.total, (k + 1) * size + 1)
        if self.trail_drawn.get(key) == stop:
            return
        segs = polyline_segments(trail.points(k * size, stop), self._z)
        if len(segs) == 0:
            return
        node = self.trail_nodes.get(key)
        if node is None:
            self.trail_nodes[key] = self.scene.add_line_segments(
                f"{ROOT}/trails/{i}/{size}_{k}",
                segs,
                color,
                thickness=2.0,
                thickness_units="screen",
                visible=show,
            )
        else:
            node.points = segs.astype(np.float32)
        self.trail_drawn[key] = stop
