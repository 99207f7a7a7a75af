"""The 3-D scene of one tab: floor, obstacles, targets, robots, trails, markers.

:class:`SceneView` draws a :class:`~sandbox.session.state.SessionState` into one
client's ``client.scene``.  :meth:`SceneView.build` creates every node for a new
scenario; :meth:`SceneView.update` moves them each frame.  Meshes are built in
each object's local frame, so moving an object only changes a node's position.

Trails and telemetry markers are drawn by :class:`~sandbox.ui.tracks.TrackView`.

Dragging: obstacles, robots and target markers are dragged directly (viser
``on_drag``; in a top-down 2-D view the drag plane is the XY plane), targets also by
transform controls restricted to XY translation in 2-D.  The callbacks only enqueue
drag commands (:class:`~sandbox.session.commands.DragCommand`); the session thread hands
them to :meth:`SceneView.drag`, which keeps the grab bookkeeping and turns them into
moves.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import viser

from sandbox.core.geometry import Box, Circle, Shape, Sphere
from sandbox.report.framing import world_extent
from sandbox.report.style import COLORS, ROBOT_COLORS, Scale, tint
from sandbox.session import commands as c
from sandbox.session.state import SessionState
from sandbox.ui.labels import LabelLayout, label_em
from sandbox.ui.meshes import (
    box_edges,
    circle_ring,
    obstacle_mesh,
    polyline_segments,
    scale_bar,
    xyz,
)
from sandbox.ui.tracks import TrackView

__all__ = ["SceneView", "gizmo_drag_command", "node_drag_command"]

ROOT = "/sandbox"
#: Layout ranks of the scene's labels (lower ranks are placed first and never moved
#: by higher ones): stationary points 0 (:mod:`sandbox.ui.analysisview`), then these,
#: then the telemetry markers (:mod:`sandbox.ui.tracks`).
TARGET_RANK, ROBOT_RANK = 1, 2
ObstacleNode = viser.MeshHandle | viser.IcosphereHandle | viser.BoxHandle


def _xy(p: np.ndarray) -> tuple[float, float]:
    return float(p[0]), float(p[1])


_PHASES: dict[str, type[c.DragCommand]] = {
    "start": c.BeginDrag,
    "update": c.Drag,
    "end": c.EndDrag,
}


def node_drag_command(
    event: viser.SceneNodeDragEvent,  # type: ignore[type-arg]
    kind: c.DragKind,
    key: int | str,
) -> c.DragCommand:
    """The command for one phase of a node drag (callback side: reads only the event)."""
    pointer = event.start_position if event.phase == "start" else event.end_position
    return _PHASES[event.phase](kind, key, tuple(float(v) for v in pointer))


def gizmo_drag_command(event: viser.TransformControlsEvent, tid: str) -> c.DragCommand:
    """The command for one phase of a target gizmo drag (callback side)."""
    pos = tuple(float(v) for v in event.target.position)
    return _PHASES[event.phase]("gizmo", tid, pos)


def _place(node: viser.SceneNodeHandle, xyz: np.ndarray) -> None:
    """Set a node's position when it changed (exact compare: cheaper than viser's)."""
    if tuple(node.position) != tuple(xyz):
        node.position = xyz


def _yaw(theta: float) -> tuple[float, float, float, float]:
    return (float(np.cos(theta / 2)), 0.0, 0.0, float(np.sin(theta / 2)))


class SceneView:
    """Scene nodes of one tab; only the session loop thread calls its methods."""

    def __init__(self, scene: viser.SceneApi, enqueue: Callable[[c.Command], None]) -> None:
        self.scene = scene
        self.enqueue = enqueue
        self.scale = Scale(1.0)
        self.dim = 2
        self.obstacles: list[ObstacleNode] = []
        self.targets: dict[str, viser.TransformControlsHandle] = {}
        self.robots: list[viser.FrameHandle] = []
        #: Per robot, the frame that turns with its heading (body, nose): the robot's
        #: own frame only translates, so its label's offset holds in world axes.
        self.turns: list[viser.FrameHandle] = []
        self.labels: list[viser.LabelHandle] = []
        self.sensors: list[viser.LineSegmentsHandle] = []
        self.starts: list[viser.LineSegmentsHandle] = []
        #: Where the labels go (shared with the telemetry's and the analysis glyphs').
        self.layout = LabelLayout()
        self.tracks = TrackView(scene, self.layout)
        #: Targets whose gizmo is being dragged (the browser moves it; :meth:`update`
        #: leaves it alone).
        self.dragging: set[str] = set()
        self._label_text: list[str] = []
        self._target_labels: dict[str, viser.LabelHandle] = {}
        self._label_gap: list[float] = []
        self._placed = -1  # world_rev the static nodes were placed for
        #: Per dragged object: its node's position and the pointer at the grab.
        self._grabs: dict[tuple[str, int | str], tuple[np.ndarray, np.ndarray]] = {}

    # -- building --------------------------------------------------------------

    def clear(self) -> None:
        """Remove every node of the sandbox."""
        self.scene.remove_by_name(ROOT)
        self.obstacles, self.robots, self.labels, self.sensors, self.starts = [], [], [], [], []
        self.turns = []
        self.targets = {}
        self.layout.reset(self.layout.em)
        self.tracks.clear(self.scale, self.dim)
        self.dragging = set()
        self._grabs = {}
        self._label_text = []
        self._target_labels = {}
        self._label_gap = []
        self._placed = -1

    def build(self, state: SessionState) -> None:
        """Create every node for the state's scenario (after :meth:`clear`)."""
        self.clear()
        setup = state.setup
        if setup is None:
            return
        world = setup.world
        self.dim = world.dim
        lo, hi = (np.asarray(b, dtype=float) for b in world.bounds)
        radii = [state.robot_radius(i) for i in range(len(setup.robots))]
        self.scale = Scale(float(np.max(hi - lo)), min(radii, default=float("inf")))
        self.layout.reset(label_em(world_extent(setup)) if self.dim == 2 else self.scale.label_em)
        self.tracks.clear(self.scale, self.dim)
        self._floor(lo, hi)
        shapes, _, _ = world.shapes_at(state.sim.t if state.sim else 0.0)
        for i, shape in enumerate(shapes):
            self.obstacles.append(self._obstacle(i, shape))
        for tid, target in world.targets.items():
            self.targets[tid] = self._target(tid, target.at(0.0).position)
        for i, robot in enumerate(setup.robots):
            self._robot(i, robot.id, state)

    def _floor(self, lo: np.ndarray, hi: np.ndarray) -> None:
        cell = self.scale.grid_cell()
        center = (lo + hi) / 2.0
        size = hi - lo
        z0 = float(lo[2]) if self.dim == 3 else -0.002 * self.scale.span
        self.scene.add_grid(
            f"{ROOT}/floor",
            width=float(size[0]),
            height=float(size[1]),
            plane="xy",
            cell_size=cell,
            section_size=cell * 5,
            cell_color=COLORS["grid_cell"],
            section_color=COLORS["grid_section"],
            plane_color=COLORS["floor"],
            plane_opacity=1.0,
            shadow_opacity=0.0,
            fade_distance=1e6,
            position=(float(center[0]), float(center[1]), z0),
        )
        if self.dim == 2:
            corners = np.array([lo, [hi[0], lo[1]], hi, [lo[0], hi[1]], lo])
            edges = polyline_segments(corners, 0.0)
        else:
            edges = box_edges(size / 2.0) + center
        self.scene.add_line_segments(
            f"{ROOT}/bounds",
            edges,
            COLORS["bounds"],
            thickness=1.5,
            thickness_units="screen",
        )
        if self.dim == 2:
            bar, length = scale_bar(lo, hi)
            self.scene.add_line_segments(
                f"{ROOT}/scale", bar, COLORS["scale_bar"], thickness=2.5, thickness_units="screen"
            )
            mid = bar[0].mean(axis=0)
            w, h = self.layout.size(f"{length:g} m", 0.9)
            self.layout.reserve(
                "scene", "scale", (mid[0] - w / 2, mid[1] - h, mid[0] + w / 2, mid[1])
            )
            self.scene.add_label(
                f"{ROOT}/scale/label", f"{length:g} m", position=(mid[0], mid[1], 0.0),
                anchor="top-center", font_screen_scale=0.9,
            )  # fmt: skip

    def _obstacle(self, i: int, shape: Shape) -> ObstacleNode:
        name = f"{ROOT}/obstacles/{i}"
        ref = xyz(shape.reference)
        node: ObstacleNode
        if isinstance(shape, Sphere):
            node = self.scene.add_icosphere(
                name, radius=shape.radius, color=COLORS["obstacle_3d"], position=ref
            )
        elif isinstance(shape, Box):
            node = self.scene.add_box(
                name, color=COLORS["obstacle_3d"], dimensions=shape.size, position=ref
            )
        else:
            verts, faces = obstacle_mesh(shape, self.scale.height, self.scale.span / 2000.0)
            node = self.scene.add_mesh_simple(
                name,
                verts,
                faces,
                color=COLORS["obstacle"],
                flat_shading=True,
                cast_shadow=False,
                receive_shadow=False,
                position=ref,
            )

        @node.on_drag
        async def _(event: viser.SceneNodeDragEvent) -> None:  # type: ignore[type-arg]
            self.enqueue(node_drag_command(event, "obstacle", i))

        return node

    def drag(self, command: c.DragCommand) -> c.Command | None:
        """Track one drag phase and return the move it makes, if any (session thread).

        A node drag moves the object to its node's position at the grab plus the
        pointer's travel in the drag plane; a gizmo drag moves the target to the
        gizmo.  Drags of objects that no longer exist (the scene was rebuilt) are
        dropped.
        """
        kind, key = command.kind, command.key
        pointer = np.asarray(command.pointer, dtype=float)
        if kind == "gizmo":
            if isinstance(command, c.BeginDrag):
                self.dragging.add(str(key))
            elif isinstance(command, c.EndDrag):
                self.dragging.discard(str(key))
            if str(key) not in self.targets:
                return None
            pos = pointer
        elif isinstance(command, c.BeginDrag):
            node = self._drag_origin(kind, key)
            if node is not None:
                origin = np.asarray(node.position, dtype=float).copy()
                self._grabs[(kind, key)] = (origin, pointer)
            return None
        else:
            end = isinstance(command, c.EndDrag)
            grab = self._grabs.pop((kind, key), None) if end else self._grabs.get((kind, key))
            if grab is None:
                return None
            pos = grab[0] + (pointer - grab[1])
        p = tuple(float(v) for v in pos[: self.dim])
        end = isinstance(command, c.EndDrag)
        if kind == "obstacle":
            return c.MoveObstacle(int(key), p, end, issued=command.issued)
        if kind == "robot":
            return c.MoveRobotStart(int(key), p, end, issued=command.issued)
        return c.MoveTarget(str(key), p, end, issued=command.issued)

    def _drag_origin(self, kind: str, key: int | str) -> viser.SceneNodeHandle | None:
        """The node whose position a drag of ``kind``/``key`` moves."""
        nodes: list[ObstacleNode] | list[viser.FrameHandle]
        if kind == "target":
            return self.targets.get(str(key))
        nodes = self.obstacles if kind == "obstacle" else self.robots
        k = int(key)
        return nodes[k] if 0 <= k < len(nodes) else None

    def _target(self, tid: str, position: np.ndarray) -> viser.TransformControlsHandle:
        s = self.scale
        name = f"{ROOT}/targets/{tid}"
        planar = self.dim == 2
        ctrl = self.scene.add_transform_controls(
            name,
            scale=s.gizmo,
            active_axes=(True, True, not planar),
            disable_rotations=True,
            depth_test=False,
            position=xyz(position, 3.0 * s.lift if planar else 0.0),
        )
        if planar:
            self.scene.add_line_segments(
                f"{name}/ring",
                np.concatenate([circle_ring(s.detail * 1.6), circle_ring(s.detail * 0.9)]),
                COLORS["goal"],
                thickness=2.5,
                thickness_units="screen",
            )
        dot = self.scene.add_icosphere(
            f"{name}/dot", radius=s.detail * 0.8, color=COLORS["goal"], cast_shadow=False
        )
        label = self.scene.add_label(f"{name}/label", tid, font_screen_scale=0.9)
        self._target_labels[tid] = label
        self.layout.track(
            "scene", ("target", tid), label, _xy(position), tid, s.marker * 1.8, 0.9, TARGET_RANK
        )

        @dot.on_drag
        async def _(event: viser.SceneNodeDragEvent) -> None:  # type: ignore[type-arg]
            self.enqueue(node_drag_command(event, "target", tid))

        @ctrl.on_update
        async def _(event: viser.TransformControlsEvent) -> None:
            self.enqueue(gizmo_drag_command(event, tid))

        return ctrl

    def _robot(self, i: int, rid: str, state: SessionState) -> None:
        assert state.setup is not None and state.sim is not None
        s = self.scale
        color = ROBOT_COLORS[i % len(ROBOT_COLORS)]
        robot = state.setup.robots[i]
        radius = state.robot_radius(i)
        body_r = radius if radius > 0 else s.marker * 0.6
        z = 1.5 * s.lift if self.dim == 2 else 0.0
        pos = state.sim.positions()[i]
        base = f"{ROOT}/robots/{i}"
        frame = self.scene.add_frame(base, show_axes=False, position=xyz(pos, z))
        self.turns.append(self.scene.add_frame(f"{base}/turn", show_axes=False))
        body: viser.MeshHandle | viser.IcosphereHandle
        if self.dim == 2:
            verts, faces = obstacle_mesh(Circle((0.0, 0.0), body_r), s.lift * 0.5, body_r / 100)
            body = self.scene.add_mesh_simple(
                f"{base}/turn/body", verts, faces, color=color, cast_shadow=False
            )
        else:
            body = self.scene.add_icosphere(
                f"{base}/turn/body", radius=body_r, color=color, cast_shadow=False
            )
        if robot.model.kind != "double_integrator":
            nose = np.array([[[0.0, 0.0, s.lift], [max(body_r * 1.7, s.detail * 2), 0.0, s.lift]]])
            self.scene.add_line_segments(
                f"{base}/turn/heading", nose, (20, 20, 20), thickness=2.5,
                thickness_units="screen",
            )  # fmt: skip
        rs = robot.model_params.sensor_range  # a centre distance, as the controllers read it
        ring = circle_ring(rs, 0.0, 96)
        self.sensors.append(
            self.scene.add_line_segments(
                f"{base}/sensor", ring, tint(color, 0.45), thickness=1.2, thickness_units="screen"
            )
        )
        label = self.scene.add_label(f"{base}/label", rid, font_screen_scale=0.9)
        self.labels.append(label)
        self._label_text.append(rid)
        self._label_gap.append(body_r * 0.8)
        self.layout.track(
            "scene", ("robot", i), label, _xy(pos), rid, body_r * 0.8, 0.9, ROBOT_RANK
        )
        start = xyz(robot.x0[: self.dim], z * 0.9)
        self.starts.append(
            self.scene.add_line_segments(
                f"{ROOT}/starts/{i}",
                circle_ring(body_r, 0.0, 48),
                tint(color, 0.3),
                thickness=1.5,
                thickness_units="screen",
                position=start,
            )
        )
        self.robots.append(frame)

        @body.on_drag
        async def _(event: viser.SceneNodeDragEvent) -> None:  # type: ignore[type-arg]
            self.enqueue(node_drag_command(event, "robot", i))

    # -- per frame -------------------------------------------------------------

    def update(self, state: SessionState) -> None:
        """Move every node to the state's current time (only nodes that moved are sent)."""
        sim, setup = state.sim, state.setup
        if sim is None or setup is None:
            return
        t = sim.t
        world = setup.world
        moving = not world.static or any(not g.motion.is_static for g in world.targets.values())
        if moving or self._placed != state.world_rev:
            self._placed = state.world_rev
            for i, obstacle in enumerate(world.obstacles):
                if i < len(self.obstacles):
                    ref = obstacle.motion.at(t, obstacle.shape.reference).position
                    _place(self.obstacles[i], xyz(ref, 0.0))
            for tid, ctrl in self.targets.items():
                p = world.targets[tid].at(t).position
                if tid not in self.dragging:
                    _place(ctrl, xyz(p, 3.0 * self.scale.lift if self.dim == 2 else 0.0))
                gap, label = self.scale.marker * 1.8, self._target_labels[tid]
                self.layout.track(
                    "scene", ("target", tid), label, _xy(p), tid, gap, 0.9, TARGET_RANK
                )
            z = 1.5 * self.scale.lift if self.dim == 2 else 0.0
            for i, start in enumerate(self.starts):
                _place(start, xyz(setup.robots[i].x0[: self.dim], z * 0.9))
        pos = sim.positions()
        headings = _headings(sim)
        z = 1.5 * self.scale.lift if self.dim == 2 else 0.0
        sensors = state.overlays["sensors"]
        for i, frame in enumerate(self.robots):
            _place(frame, xyz(pos[i], z))
            if headings[i] is not None:
                q = _yaw(float(headings[i]))  # type: ignore[arg-type]
                if tuple(self.turns[i].wxyz) != q:
                    self.turns[i].wxyz = q
            self.sensors[i].visible = sensors  # a scene node's setter is cheap (~1 µs)
            self._update_label(state, i, _xy(pos[i]))
        self.tracks.update(state)
        self.layout.commit()

    def _update_label(self, state: SessionState, i: int, at: tuple[float, float]) -> None:
        """The robot's label reads its stage (and a collision); laid out where it is."""
        assert state.setup is not None
        text = state.setup.robots[i].id
        tel = state.telemetry_of(i)
        if tel is not None:
            telemetry, k = tel
            names = telemetry.stage_names
            if len(names) > 1:
                text = f"{text} · {names[int(telemetry.stage[k])]}"
        if state.sim is not None and state.sim.collided[i]:
            text += " · collided"
        if self._label_text[i] != text:
            self._label_text[i] = text
            self.labels[i].text = text
        label, gap = self.labels[i], self._label_gap[i]
        self.layout.track("scene", ("robot", i), label, at, text, gap, 0.9, ROBOT_RANK)


def _headings(sim: object) -> list[float | None]:
    """Each robot's heading (unicycle-type models) or ``None``."""
    out: list[float | None] = [None] * len(sim.setup.robots)  # type: ignore[attr-defined]
    for g, x in zip(sim.groups, sim.x, strict=True):  # type: ignore[attr-defined]
        st = g.model.observe(g.model_params, x)
        if st.heading is not None:
            for k, r in enumerate(g.members):
                out[r] = float(st.heading[k])
    return out
