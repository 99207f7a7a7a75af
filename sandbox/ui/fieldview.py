"""Field overlays of one tab: level curves, repelling regions, highlighted contours,
stationary points.

The field of the selected robot (its goal, radius and gains) is recomputed only
when something it depends on changes: the world or gains (``world_rev``), the
selected robot, a moving goal or obstacle (at most 5 times a second), or the
slice height in 3-D.  Stationary points (``sandbox.core.analysis.stationary``) are
searched on a background thread, latest request wins.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from sandbox.core.analysis.field import PotentialField
from sandbox.core.analysis.stationary import find_stationary_points
from sandbox.ui.meshes import region_outline
from sandbox.ui.overlays import (
    POTENTIALS,
    FieldGrid,
    FieldParams,
    compute_field,
    field_params,
    level_curves,
    nearest_curve,
)
from sandbox.ui.state import SessionState
from sandbox.ui.style import COLORS, Scale, level_colors

__all__ = ["FieldView", "LatestWorker"]

ROOT = "/sandbox"
_DYNAMIC_PERIOD = 0.2
#: Stationary points are searched once the field has not changed for this long
#: (not on every step of a drag).
_SETTLE = 0.25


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


class FieldView:
    """Field overlay nodes; only the session loop thread calls its methods."""

    def __init__(self, scene: viser.SceneApi, worker: LatestWorker | None = None) -> None:
        self.scene = scene
        self.worker = worker
        self.grid: FieldGrid | None = None
        self.scale = Scale(1.0)
        self.compute_ms = 0.0
        self.stationary: list[tuple[np.ndarray, str]] = []
        self._key: object = None
        self._edit_key: object = None
        self._motion_key: object = None
        self._requested: object = None
        self._stationary_for: object = None
        self._stationary_on: bool | None = None
        self._markers = False
        self._last = 0.0
        self._curves: dict[str, viser.LineSegmentsHandle] = {}
        self._shown: dict[str, bool] = {}
        self._highlight: dict[str, float] = {}
        self._regions_key: object = None

    def clear(self) -> None:
        """Forget drawn state (after the scene root was removed)."""
        self._key = self._edit_key = self._motion_key = self._regions_key = None
        self._requested = self._stationary_for = self._stationary_on = None
        self._markers = False
        self._curves, self._shown, self._highlight = {}, {}, {}
        self.stationary = []
        self.grid = None

    def _params(self, state: SessionState) -> tuple[FieldParams, float | None]:
        assert state.setup is not None and state.sim is not None
        i = state.robot
        robot = state.setup.robots[i]
        goal = state.setup.world.targets[robot.target].at(state.sim.t).position
        params = field_params(robot.controller_params, state.robot_radius(i), goal)
        z = None
        if state.dim == 3:
            cell = self.scale.span / 100.0
            z = round(float(state.sim.positions()[i][2]) / cell) * cell
        return params, z

    def update(self, state: SessionState, *, force: bool = False) -> bool:
        """Recompute and redraw what changed; True when the field was recomputed."""
        setup, sim = state.setup, state.sim
        if setup is None or sim is None or not setup.robots:
            return False
        lo, hi = (np.asarray(b, dtype=float) for b in setup.world.bounds)
        self.scale = Scale(float(np.max(hi - lo)))
        params, z = self._params(state)
        edit_key = (state.scene_rev, state.world_rev, state.robot)
        motion_key = (params.goal, z, None if setup.world.static else sim.t)
        now = time.perf_counter()
        recompute = force or self.grid is None or edit_key != self._edit_key
        if not recompute and motion_key != self._motion_key:
            recompute = now - self._last >= _DYNAMIC_PERIOD
        if recompute:
            start = time.perf_counter()
            shapes, _, _ = setup.world.shapes_at(sim.t)
            self.grid = compute_field(tuple(shapes), setup.world.bounds, params, z=z)
            self._edit_key, self._motion_key, self._last = edit_key, motion_key, now
            self._key = (edit_key, motion_key)
            self._shown, self._highlight = {}, {}
            self._draw_curves(state)
            self.compute_ms = (time.perf_counter() - start) * 1e3
            self._stationary_for = None
        else:
            self._draw_curves(state)
        self._draw_highlight(state)
        self._draw_regions(state, params)
        self._draw_stationary(state, params)
        return recompute

    def _z(self) -> float:
        if self.grid is not None and self.grid.z is not None:
            return self.grid.z
        return 0.001 * self.scale.span

    def _draw_curves(self, state: SessionState) -> None:
        assert self.grid is not None
        for potential in POTENTIALS:
            on = state.overlays.get(potential, False)
            if self._shown.get(potential) == on:
                continue
            self._shown[potential] = on
            name = f"{ROOT}/field/{potential}"
            if not on:
                if potential in self._curves:
                    self._curves[potential].visible = False
                continue
            curves = level_curves(self.grid, potential)
            if curves.count == 0:
                if potential in self._curves:
                    self._curves[potential].visible = False
                continue
            pts = np.concatenate(
                [curves.segments, np.full((curves.count, 2, 1), self._z())], axis=2
            )
            colors = level_colors(potential, len(curves.levels))[curves.level_index]
            self._curves[potential] = self.scene.add_line_segments(
                name,
                pts,
                np.repeat(colors[:, None, :], 2, axis=1),
                thickness=self.scale.line,
                thickness_units="screen",
            )

    def _draw_highlight(self, state: SessionState) -> None:
        """Telemetry ``contours``: the named potential's level, for the selected robot."""
        tel = state.telemetry_of(state.robot)
        wanted: dict[str, float] = {}
        anchor = np.zeros(2)
        if tel is not None and state.overlays.get("telemetry", True) and self.grid is not None:
            telemetry, k = tel
            for name, levels in telemetry.contours.items():  # type: ignore[attr-defined]
                level = float(levels[k])
                if name in POTENTIALS and np.isfinite(level):
                    wanted[name] = level
            assert state.sim is not None
            anchor = state.sim.positions()[state.robot]
            points = telemetry.points  # type: ignore[attr-defined]
            for key in ("planned_goal", "virtual_goal", *points):
                if key in points and np.all(np.isfinite(points[key][k])):
                    anchor = np.asarray(points[key][k], dtype=float)
                    break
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
            segs = nearest_curve(self.grid, name, wanted_level, anchor)  # type: ignore[arg-type]
            self._highlight[name] = wanted_level
            if len(segs) == 0:
                self.scene.remove_by_name(node_name)
                continue
            pts = np.concatenate([segs, np.full((len(segs), 2, 1), self._z() * 2)], axis=2)
            self.scene.add_line_segments(
                node_name, pts, COLORS["highlight"], thickness=3.0, thickness_units="screen"
            )

    def _draw_regions(self, state: SessionState, params: FieldParams) -> None:
        assert state.setup is not None
        on = state.overlays.get("regions", True)
        key = (state.scene_rev, params.D, params.radius, on)  # local frame: drags keep it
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
            segs = region_outline(shape, params.D + params.radius, z)
            self.scene.add_line_segments(
                name, segs, COLORS["region"], thickness=1.3, thickness_units="screen"
            )

    def _request_stationary(self, state: SessionState, params: FieldParams) -> None:
        assert state.setup is not None and state.sim is not None
        assert self.worker is not None
        shapes, _, _ = state.setup.world.shapes_at(state.sim.t)
        lo, hi = (np.asarray(b, dtype=float) for b in state.setup.world.bounds)
        goal = np.asarray(params.goal, dtype=float)
        p = params
        field = PotentialField(tuple(shapes), goal, p.k_att, p.k_rep, p.D, p.radius, (lo, hi))

        def job() -> list[tuple[np.ndarray, str]]:
            found = find_stationary_points(field)
            return [(np.asarray(pt.position, dtype=float), str(pt.kind)) for pt in found.points]

        self._requested = self._key
        self.worker.submit(self._key, job)

    def _draw_stationary(self, state: SessionState, params: FieldParams) -> None:
        """Markers of the stationary points of the current field (needs a worker)."""
        on = bool(state.overlays.get("stationary", True))
        if self.worker is None:
            return
        settled = time.perf_counter() - self._last >= _SETTLE
        if on and settled and self._stationary_for != self._key and self._requested != self._key:
            self._request_stationary(state, params)
        done = self.worker.take()
        changed = False
        if done is not None and done[0] == self._key and not isinstance(done[1], Exception):
            self.stationary = done[1]
            self._stationary_for = self._key
            changed = True
        stale = self._markers and self._stationary_for != self._key
        if not changed and not stale and on == self._stationary_on:
            return
        self._stationary_on = on
        self.scene.remove_by_name(f"{ROOT}/stationary")
        self._markers = False
        if not on or self._stationary_for != self._key:
            return
        self._markers = bool(self.stationary)
        s = self.scale
        for j, (pos, kind) in enumerate(self.stationary):
            color = {
                "local_minimum": COLORS["stationary_min"],
                "saddle": COLORS["stationary_saddle"],
            }.get(kind, COLORS["stationary_max"])
            p = np.array([pos[0], pos[1], pos[2] if len(pos) > 2 else 3.0 * s.height])
            base = f"{ROOT}/stationary/{j}"
            self.scene.add_icosphere(
                base,
                radius=s.marker * 0.45,
                color=color,
                subdivisions=1,
                position=p,
                cast_shadow=False,
            )
