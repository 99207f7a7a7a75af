"""Field overlays of one tab: level curves, repelling regions, highlighted contours,
stationary points.

The field of the selected robot (its goal, radius and gains) is recomputed only
when something it depends on changes: the world or gains (``world_rev``), the
selected robot, a moving goal or obstacle (at most 5 times a second), or the
slice height in 3-D (on a coarser grid while an edit goes on, then in full).
The grid and the level sets are computed on the session's
field thread (latest request wins) so a drag moves the obstacle at once and the
curves follow when ready; each level set is one line-segment node whose points
are replaced in place.  The analysis (stationary points, …) is
:mod:`sandbox.ui.analysisview`'s.
"""

from __future__ import annotations

import collections
import threading
import time
import typing
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from sandbox.core.analysis.field import PotentialField
from sandbox.core.controllers.channels import LevelCurve
from sandbox.report.field_grid import (
    POTENTIALS,
    FieldGrid,
    Potential,
    compute_field,
    level_sets,
    nearest_curve,
)
from sandbox.report.style import COLORS, Scale, level_colors
from sandbox.session.state import SessionState
from sandbox.sim.batch import field_for_robot
from sandbox.ui.meshes import region_outline

__all__ = ["FieldView", "LatestWorker"]

ROOT = "/sandbox"
_DYNAMIC_PERIOD = 0.2
#: Grid nodes per side: while an edit goes on (within _SETTLE s of the last one) the
#: field is sampled coarser, so a drag's updates cost a third; then in full.
_COARSE, _FINE, _SETTLE = 120, 200, 0.35
#: Level curves are simplified to this fraction of a grid cell (sub-pixel).
_SIMPLIFY = 0.35


class LatestWorker:
    """A thread that runs the most recently submitted job; older pending jobs are dropped."""

    def __init__(self, name: str) -> None:
        self._lock = threading.Condition()
        self._job: tuple[object, Callable[[], Any]] | None = None
        self._result: tuple[object, Any] | None = None
        self._stop = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, key: object, job: Callable[[], Any]) -> None:
        with self._lock:
            self._job = (key, job)
            self._lock.notify()

    def take(self) -> tuple[object, Any] | None:
        """The latest finished ``(key, result)``, once."""
        with self._lock:
            out, self._result = self._result, None
            return out

    def _run(self) -> None:
        while True:
            with self._lock:
                while self._job is None and not self._stop:
                    self._lock.wait()
                if self._stop:
                    return
                key, job = self._job  # type: ignore[misc]
                self._job = None
            try:
                result = job()
            except Exception as e:  # report, never kill the worker
                result = e
            with self._lock:
                self._result = (key, result)

    def stop(self, timeout: float = 2.0) -> None:
        with self._lock:
            self._stop = True
            self._lock.notify()
        self._thread.join(timeout)


#: A computed field: the grid, the level sets of the potentials shown, and its cost (ms).
_FieldResult = tuple[FieldGrid, dict[str, list[np.ndarray]], float]


def _field_job(
    field: PotentialField,
    z: float | None,
    potentials: tuple[Potential, ...],
    resolution: int = 200,
) -> Callable[[], _FieldResult]:
    """The work of one field update, for the field worker (pure: no scene access)."""

    def job() -> _FieldResult:
        start = time.perf_counter()
        grid = compute_field(field, z=z, resolution=resolution)
        cell = float(grid.x[1] - grid.x[0]) if len(grid.x) > 1 else 0.0
        sets: dict[str, list[np.ndarray]] = {
            p: level_sets(grid, p, tolerance=_SIMPLIFY * cell)[1] for p in potentials
        }
        return grid, sets, (time.perf_counter() - start) * 1e3

    return job


class FieldView:
    """Field overlay nodes; only the session loop thread calls its methods."""

    def __init__(
        self,
        scene: viser.SceneApi,
        field_worker: LatestWorker | None = None,
        *,
        clock: Callable[[], float] = time.perf_counter,
        period: float = _DYNAMIC_PERIOD,
    ) -> None:
        """``clock`` (s) paces the recomputations of a moving field, at most one per
        ``period``; a recorded replay passes its own playback clock."""
        self.scene = scene
        self.field_worker = field_worker
        self._clock = clock
        self._period = period
        self._asked: object = None
        self._seq = self._drawn_seq = self._scene_seq = 0
        self._edited = -1e9
        self._resolution = _FINE
        self._sets: dict[str, list[np.ndarray]] = {}
        #: Seconds from an edit to the level curves that show it (recent ones).
        self.curve_latencies: collections.deque[float] = collections.deque(maxlen=100)
        self.grid: FieldGrid | None = None
        self.scale = Scale(1.0)
        self.compute_ms = 0.0
        self._key: object = None
        self._edit_key: object = None
        self._motion_key: object = None
        self._last = 0.0
        self._curves: dict[str, dict[int, viser.LineSegmentsHandle]] = {}
        self._slice_key: object = None
        self._shown: dict[str, tuple[bool, int | None]] = {}
        #: Field recomputations so far (each one a new grid).
        self.generation = 0
        self._highlight: dict[str, float] = {}
        self._regions_key: object = None

    def clear(self) -> None:
        """Forget drawn state (after the scene root was removed)."""
        self._key = self._edit_key = self._motion_key = self._regions_key = None
        self._asked, self._sets = None, {}
        self._scene_seq = self._seq + 1  # results asked before the rebuild are void
        self._curves, self._shown, self._highlight = {}, {}, {}
        self._slice_key = None
        self.grid = None

    def _goal(self, state: SessionState) -> tuple[tuple[float, ...], float | None]:
        """The selected robot's goal now and, in 3-D, the slice height."""
        assert state.setup is not None and state.sim is not None
        i = state.robot
        robot = state.setup.robots[i]
        goal = state.setup.world.targets[robot.target].at(state.sim.t).position
        z = None
        if state.dim == 3:
            cell = self.scale.span / 100.0
            z = round(float(state.sim.positions()[i][2]) / cell) * cell
        return tuple(float(c) for c in goal), z

    def update(self, state: SessionState, *, force: bool = False) -> bool:
        """Recompute (off the loop thread when there is a field worker) and redraw what
        changed; True when a new field was drawn."""
        setup, sim = state.setup, state.sim
        if setup is None or sim is None or not setup.robots:
            return False
        lo, hi = (np.asarray(b, dtype=float) for b in setup.world.bounds)
        self.scale = Scale(float(np.max(hi - lo)))
        goal, z = self._goal(state)
        edit_key = (state.scene_rev, state.world_rev, state.robot)
        motion_key = (goal, z, None if setup.world.static else sim.t)
        now = self._clock()
        edited = edit_key != self._edit_key
        old = self._edit_key
        if edited and isinstance(old, tuple) and edit_key[0] == old[0]:
            self._edited = now  # an edit (not a new scenario): coarse while it goes on
        coarse = now - self._edited < _SETTLE
        recompute = force or self._asked is None or edited
        if not recompute and motion_key != self._motion_key:
            recompute = now - self._last >= self._period
        if not recompute and not coarse and self._resolution < _FINE:
            recompute = True  # the drag has settled: the full-resolution field
        if recompute:
            self._edit_key, self._motion_key, self._last = edit_key, motion_key, now
            # The field the controller's spec declares, as analyze and the basin maps see it.
            field, _ = field_for_robot(setup, setup.robots[state.robot], sim.t)
            on = tuple(p for p in POTENTIALS if state.overlays.get(p, False))
            self._resolution = _COARSE if coarse else _FINE
            job = _field_job(field, z, on, self._resolution)
            self._seq += 1
            key = (edit_key, motion_key)
            self._asked = key
            asked_at = state.last_command_issued or time.perf_counter()
            if self.field_worker is None:
                self._install(key, job(), asked_at)
            else:
                self.field_worker.submit((self._seq, key, asked_at), job)
        fresh = self._take()
        if self.grid is None:
            return False
        self._draw_curves(state)
        self._draw_slice(state)
        self._draw_highlight(state)
        self._draw_regions(state, self.grid.field)
        return fresh

    def _take(self) -> bool:
        """Install the field worker's result if it is newer than the one drawn.

        During a drag the worker is always a request or two behind; drawing each
        newer result keeps the curves moving with the obstacle.
        """
        if self.field_worker is None:
            return False
        done = self.field_worker.take()
        if done is None or isinstance(done[1], Exception):
            return False
        tag, result = done
        seq, key, asked_at = typing.cast(tuple[int, object, float], tag)
        if seq <= self._drawn_seq or seq < self._scene_seq:
            return False
        self._drawn_seq = seq
        self._install(key, result, asked_at)
        return True

    def _install(self, key: object, result: _FieldResult, asked_at: float) -> None:
        self.grid, self._sets, self.compute_ms = result
        self._key = key
        self.generation += 1
        self._highlight = {}
        self.curve_latencies.append(time.perf_counter() - asked_at)

    def _z(self) -> float:
        if self.grid is not None and self.grid.z is not None:
            return self.grid.z
        return 0.001 * self.scale.span

    def _draw_curves(self, state: SessionState) -> None:
        """One line-segment node per level set; a new field only replaces their points."""
        assert self.grid is not None
        cell = float(self.grid.x[1] - self.grid.x[0]) if len(self.grid.x) > 1 else 0.0
        for potential in POTENTIALS:
            on = bool(state.overlays.get(potential, False))
            key = (on, self.generation if on else None)
            if self._shown.get(potential) == key:
                continue
            self._shown[potential] = key
            nodes = self._curves.setdefault(potential, {})
            if not on:
                for hidden in nodes.values():
                    hidden.visible = False
                continue
            per_level = self._sets.get(potential)
            if per_level is None:  # turned on since this field was computed
                per_level = level_sets(self.grid, potential, tolerance=_SIMPLIFY * cell)[1]
                self._sets[potential] = per_level
            colors = level_colors(potential, len(per_level))
            z = self._z()
            for k, segs in enumerate(per_level):
                node = nodes.get(k)
                if len(segs) == 0:
                    if node is not None:
                        node.visible = False
                    continue
                pts = np.concatenate([segs, np.full((len(segs), 2, 1), z)], axis=2)
                if node is None:
                    nodes[k] = self.scene.add_line_segments(
                        f"{ROOT}/field/{potential}/{k}",
                        pts,
                        (int(colors[k][0]), int(colors[k][1]), int(colors[k][2])),
                        thickness=self.scale.line,
                        thickness_units="screen",
                    )
                    continue
                node.points = pts.astype(np.float32)
                node.colors = colors[k]
                node.visible = True
            for k, extra in nodes.items():
                if k >= len(per_level):
                    extra.visible = False

    def _draw_slice(self, state: SessionState) -> None:
        """In 3-D, the plane the level curves lie on (translucent), labelled with its height."""
        assert self.grid is not None
        g = self.grid
        on = g.z is not None and any(state.overlays.get(p, False) for p in POTENTIALS)
        key = (on, g.z, float(g.x[0]), float(g.x[-1]), float(g.y[0]), float(g.y[-1]))
        if key == self._slice_key:
            return
        self._slice_key = key
        name = f"{ROOT}/field/slice"
        if not on or g.z is None:
            self.scene.remove_by_name(name)
            return
        x0, x1, y0, y1, z = float(g.x[0]), float(g.x[-1]), float(g.y[0]), float(g.y[-1]), g.z
        verts = np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], dtype=np.float32)
        faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
        self.scene.add_mesh_simple(
            name, verts, faces, color=COLORS["slice"], opacity=0.3, side="double",
            cast_shadow=False, receive_shadow=False,
        )  # fmt: skip
        self.scene.add_label(
            f"{name}/label", f"level-curve slice z = {z:.3g} m", position=(x1, y1, z),
            anchor="bottom-right", font_screen_scale=0.85,
        )  # fmt: skip

    def _draw_highlight(self, state: SessionState) -> None:
        """The selected robot's declared :class:`~sandbox.core.controllers.channels.LevelCurve`
        overlays: the level its contour channel reports, the component nearest its
        anchor point (the robot itself while the anchor is absent)."""
        tel = state.telemetry_of(state.robot)
        wanted: dict[str, float] = {}
        anchors: dict[str, np.ndarray] = {}
        if tel is not None and state.overlays.get("telemetry", True) and self.grid is not None:
            telemetry, k = tel
            assert state.setup is not None and state.sim is not None
            spec = state.setup.robots[state.robot].controller
            for overlay in spec.overlays:
                if not isinstance(overlay, LevelCurve) or overlay.contour not in POTENTIALS:
                    continue
                contour = spec.channel(overlay.contour, "contour")
                anchor = spec.channel(overlay.anchor, "point")
                assert contour is not None and anchor is not None  # the spec checks them
                level = contour.value(telemetry, k)
                if level is None or not np.isfinite(level):
                    continue
                wanted[overlay.contour] = float(level)
                at = anchor.value(telemetry, k)
                if at is None or not np.all(np.isfinite(at)):
                    at = state.sim.positions()[state.robot]
                anchors[overlay.contour] = np.asarray(at, dtype=float)
        for name in set(self._highlight) | set(wanted):
            node_name = f"{ROOT}/field/highlight_{name}"
            wanted_level = wanted.get(name)
            old = self._highlight.get(name)
            if wanted_level is None:
                if old is not None:
                    self.scene.remove_by_name(node_name)
                    del self._highlight[name]
                continue
            if old is not None and abs(wanted_level - old) <= 1e-6 * max(1.0, abs(old)):
                continue
            assert self.grid is not None
            segs = nearest_curve(self.grid, name, wanted_level, anchors[name])  # type: ignore[arg-type]
            self._highlight[name] = wanted_level
            if len(segs) == 0:
                self.scene.remove_by_name(node_name)
                continue
            pts = np.concatenate([segs, np.full((len(segs), 2, 1), self._z() * 2)], axis=2)
            self.scene.add_line_segments(
                node_name, pts, COLORS["highlight"], thickness=3.0, thickness_units="screen"
            )

    def _draw_regions(self, state: SessionState, field: PotentialField) -> None:
        """The repelling regions (clearance < D) of the field drawn."""
        assert state.setup is not None
        on = state.overlays.get("regions", True)
        key = (state.scene_rev, field.D, field.radius, on)  # local frame: drags keep it
        if key == self._regions_key:
            return
        self._regions_key = key
        shapes = [o.shape for o in state.setup.world.obstacles]
        z = self.scale.height * 1.05 if state.dim == 2 else 0.0
        for i, shape in enumerate(shapes):
            name = f"{ROOT}/obstacles/{i}/region"
            if not on:
                self.scene.remove_by_name(name)
                continue
            segs = region_outline(shape, field.D + field.radius, z, self.scale.span / 2000.0)
            self.scene.add_line_segments(
                name, segs, COLORS["region"], thickness=1.3, thickness_units="screen"
            )
