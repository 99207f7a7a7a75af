"""Things that follow the robots: trails and telemetry markers.

Telemetry is drawn generically: every ``points`` entry of a controller's
telemetry (``planned_goal``, ``virtual_goal``, ...) becomes a labelled marker, and
every ``segments`` entry (the links of S(t), Ch. 6) a set of line segments.
Trails are drawn in chunks of 256 points, each sent once when finished; the open
chunk is drawn as 32-point pieces, so a frame re-sends at most 32 segments.
"""

from __future__ import annotations

import numpy as np
import viser

from sandbox.core.types import Telemetry
from sandbox.ui.history import Trail
from sandbox.ui.meshes import circle_ring, polyline_segments
from sandbox.ui.state import SessionState
from sandbox.ui.style import ROBOT_COLORS, Scale, telemetry_color, tint

__all__ = ["TrackView"]

ROOT = "/sandbox"
_CHUNK = 256
_PIECE = 32


def _xyz(p: np.ndarray, z: float = 0.0) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    return np.array([p[0], p[1], z]) if p.shape[0] == 2 else p[:3].copy()


class TrackView:
    """Trail and marker nodes of one tab; only the session loop thread calls it."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene
        self.scale = Scale(1.0)
        self.dim = 2
        self.markers: dict[tuple[int, str], viser.IcosphereHandle] = {}
        self.ring_radius: dict[tuple[int, str], float] = {}
        self.segment_nodes: dict[tuple[int, str], viser.LineSegmentsHandle] = {}
        self.segment_drawn: dict[tuple[int, str], bytes] = {}
        #: Trail nodes by (robot, chunk size, chunk index) and the point count drawn.
        self.trail_nodes: dict[tuple[int, int, int], viser.LineSegmentsHandle] = {}
        self.trail_drawn: dict[tuple[int, int, int], int] = {}
        self._z = 0.0
        self._reset_rev = -1

    def clear(self, scale: Scale, dim: int) -> None:
        """Forget every node (the scene root was removed) and set the world size."""
        self.scale, self.dim = scale, dim
        self.markers, self.trail_nodes, self.trail_drawn = {}, {}, {}
        self.ring_radius = {}
        self.segment_nodes, self.segment_drawn = {}, {}
        self._reset_rev = -1

    def update(self, state: SessionState) -> None:
        self._update_markers(state)
        self._update_trails(state)

    def _update_markers(self, state: SessionState) -> None:
        show = state.overlays["telemetry"]
        seen: set[tuple[int, str]] = set()
        for i in range(len(state.trails)):
            tel = state.telemetry_of(i)
            if tel is None:
                continue
            telemetry, k = tel
            points = telemetry.points
            for slot, (name, pts) in enumerate(points.items()):
                key = (i, name)
                seen.add(key)
                p = np.asarray(pts[k], dtype=float)
                node = self.markers.get(key) or self._marker(i, name, slot)
                self._ring(key, telemetry, k)
                ok = bool(np.all(np.isfinite(p))) and show
                node.visible = ok
                if ok:
                    xyz = _xyz(p, 2.5 * self.scale.lift if self.dim == 2 else 0.0)
                    if tuple(node.position) != tuple(xyz):
                        node.position = xyz
            self._segments(i, telemetry, k, show, seen)
        for key, node in self.markers.items():
            if key not in seen:
                node.visible = False
        for key, seg_node in self.segment_nodes.items():
            if key not in seen:
                seg_node.visible = False

    def _segments(
        self, i: int, telemetry: object, k: int, show: bool, seen: set[tuple[int, str]]
    ) -> None:
        """Robot ``i``'s telemetry segments; absent ones (NaN) are drawn as points."""
        z = 2.0 * self.scale.lift if self.dim == 2 else 0.0
        for name, segs in getattr(telemetry, "segments", {}).items():
            key = (i, f"segments/{name}")
            seen.add(key)
            s = np.asarray(segs[k], dtype=float)
            ok = np.all(np.isfinite(s.reshape(len(s), -1)), axis=1)
            pts = np.zeros((len(s), 2, 3), dtype=np.float32)
            for j in np.flatnonzero(ok):
                pts[j, 0], pts[j, 1] = _xyz(s[j, 0], z), _xyz(s[j, 1], z)
            if np.any(ok):
                first = pts[int(np.flatnonzero(ok)[0]), 0]
                pts[~ok] = first  # a degenerate segment keeps the array's shape
            node = self.segment_nodes.get(key)
            if node is None:
                node = self.scene.add_line_segments(
                    f"{ROOT}/telemetry/{i}/{name}",
                    pts,
                    telemetry_color(name),
                    thickness=2.0,
                    thickness_units="screen",
                )
                self.segment_nodes[key] = node
                self.segment_drawn[key] = pts.tobytes()
            elif self.segment_drawn.get(key) != pts.tobytes():
                node.points = pts
                self.segment_drawn[key] = pts.tobytes()
            node.visible = show and bool(np.any(ok))

    def _ring(self, key: tuple[int, str], telemetry: Telemetry, k: int) -> None:
        """The circle a controller asks for about its point ``key[1]`` (a child node,
        so it moves with the marker); redrawn only when its radius changes."""
        rings = telemetry.rings
        if key[1] not in rings:
            return
        radius = float(rings[key[1]][k])
        if not np.isfinite(radius) or self.ring_radius.get(key) == radius:
            return
        self.ring_radius[key] = radius
        self.scene.add_line_segments(
            f"{ROOT}/telemetry/{key[0]}/{key[1]}/ring",
            circle_ring(radius, 0.0, 96),
            telemetry_color(key[1]),
            thickness=1.5,
            thickness_units="screen",
        )

    def _marker(self, i: int, name: str, slot: int) -> viser.IcosphereHandle:
        """A telemetry point marker; ``slot`` picks the label corner (no overlaps)."""
        s = self.scale
        corners = [(1, 1, "bottom-left"), (-1, -1, "top-right"), (-1, 1, "bottom-right")]
        sx, sy, anchor = corners[slot % len(corners)] if slot < 3 else (1, -1, "top-left")
        base = f"{ROOT}/telemetry/{i}/{name}"
        node = self.scene.add_icosphere(
            base,
            radius=s.detail * 0.55,
            color=telemetry_color(name),
            subdivisions=1,
            flat_shading=True,
            cast_shadow=False,
        )
        self.scene.add_label(
            f"{base}/label",
            name.replace("_", " "),
            position=(sx * s.detail * 0.8, sy * s.detail * 0.8, 0.0),
            anchor=anchor,  # type: ignore[arg-type]
            font_screen_scale=0.75,
        )
        self.markers[(i, name)] = node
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
