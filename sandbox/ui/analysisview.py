"""The analysis of the current world on screen: stationary points, conditions, M, basins.

What is shown is ``reactive-sandbox analyze --json`` of the *edited* setup
(:func:`sandbox.report.analysis.analyze_setup`, the same functions of
:mod:`sandbox.core.analysis`), recomputed on the session's analysis thread once
an edit has settled; nothing here re-derives the math.

- Stationary points: one glyph per kind (sphere: local minimum, diamond: saddle,
  triangle: maximum; a ring marks a kink minimum), labelled ``m1``, ``s2``, …;
  clicking one (or picking it in the panel) selects it and draws the composite
  level curve through it.
- ``M = {P < Pc}`` (Lemma 2.3.3) shaded on the floor.
- An optional basin map (:func:`sandbox.sim.batch.basin_map`) on its own thread,
  with a progress line; the next edit cancels it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import viser

from sandbox.report.field_grid import nearest_curve
from sandbox.report.style import BASIN_COLORS, COLORS, Scale
from sandbox.session import commands as c
from sandbox.session.state import SessionState
from sandbox.sim.engine import Setup
from sandbox.ui.fieldview import LatestWorker
from sandbox.ui.labels import LabelLayout

__all__ = ["AnalysisResult", "AnalysisView", "analysis_job", "point_names", "stable_names"]

ROOT = "/sandbox/analysis"
_SETTLE = 0.3
_KIND_LETTER = {"local_minimum": "m", "saddle": "s", "local_maximum": "M"}
#: How far (a fraction of the bounds' largest side) a point may move in one edit and
#: keep its name.
MATCH_REACH = 0.1
#: Named points remembered (the current ones first, then those that vanished).
_MEMORY = 64
#: Layout rank of the points' labels: placed first, so moving labels never move them.
POINT_RANK = 0
Named = tuple[str, str, np.ndarray]  # name, kind, position


@dataclass(frozen=True)
class AnalysisResult:
    """The ``analyze --json`` document and the region ``M`` on its grid."""

    doc: dict[str, Any]
    axes: tuple[np.ndarray, ...] | None
    mask: np.ndarray | None
    wall_ms: float
    error: str | None = None


def point_names(points: list[dict[str, Any]]) -> list[str]:
    """``m1``, ``s2``, … in the order ``analyze`` lists the points."""
    return [f"{_KIND_LETTER.get(p['kind'], '?')}{j + 1}" for j, p in enumerate(points)]


def stable_names(
    old: list[Named], points: list[dict[str, Any]], reach: float, fresh: int
) -> tuple[list[str], int]:
    """Names for ``points`` that keep ``old``'s across an edit, and the next fresh number.

    A point takes the name of the nearest old point of its kind within ``reach``
    (closest pairs first, each old name once); the others get ``m<fresh>``,
    ``s<fresh + 1>``, … in the order ``analyze`` lists them.
    """
    pairs = []
    for j, p in enumerate(points):
        pos = np.asarray(p["position"], dtype=float)
        for k, (_, kind, at) in enumerate(old):
            if kind == p["kind"] and at.shape == pos.shape:
                d = float(np.linalg.norm(at - pos))
                if d <= reach:
                    pairs.append((d, j, k))
    names: list[str | None] = [None] * len(points)
    taken: set[int] = set()
    for _, j, k in sorted(pairs):
        if names[j] is None and k not in taken:
            names[j] = old[k][0]
            taken.add(k)
    out = []
    for j, p in enumerate(points):
        name = names[j]
        if name is None:
            name = f"{_KIND_LETTER.get(p['kind'], '?')}{fresh}"
            fresh += 1
        out.append(name)
    return out, fresh


def analysis_job(setup: Setup, index: int) -> Callable[[], AnalysisResult]:
    """The analysis of robot ``index`` of ``setup`` (runs on the analysis thread)."""

    def job() -> AnalysisResult:
        from sandbox.core.analysis.attraction import region_of_attraction
        from sandbox.report.analysis import analyze_setup
        from sandbox.sim.batch import field_for_robot

        start = time.perf_counter()
        try:
            doc = analyze_setup(setup, setup.robots[index].id)
            axes = mask = None
            if doc.get("region_of_attraction") is not None and setup.world.dim == 2:
                field, _ = field_for_robot(setup, setup.robots[index])
                region = region_of_attraction(field, doc["centripetal_threshold"])
                axes, mask = region.axes, region.mask
        except Exception as e:  # a failing analysis is reported, never raised
            text = str(e).strip().splitlines()[-1] if str(e).strip() else type(e).__name__
            return AnalysisResult({}, None, None, 0.0, f"{type(e).__name__}: {text}")
        return AnalysisResult(doc, axes, mask, (time.perf_counter() - start) * 1e3)

    return job


class _Cancelled(Exception):
    pass


class AnalysisView:
    """Analysis glyphs and shading of one tab; only the session loop thread calls it."""

    def __init__(
        self,
        scene: viser.SceneApi,
        worker: LatestWorker | None,
        enqueue: Callable[[c.Command], None],
        layout: LabelLayout | None = None,
    ) -> None:
        self.scene = scene
        #: The scene's label layout: point labels avoid the robots' and targets'.
        self.layout = layout if layout is not None else LabelLayout()
        self.worker = worker
        self.enqueue = enqueue
        self.result: AnalysisResult | None = None
        self.selected: int | None = None
        self.busy = False
        self.basin_progress: float | None = None
        self.basin_counts: dict[str, int] | None = None
        self._key: object = None
        self._asked: object = None
        self._edited = 0.0
        self._drawn: object = None
        self._curve: object = None
        self._basin_worker: LatestWorker | None = None
        self._basin_gen = 0
        self._basin_key: object = None
        self._basin_drawn: object = None
        #: The names of the current result's points (:func:`stable_names`), and what
        #: they were matched against: the named points and the next fresh number.
        self.names: list[str] = []
        self._named: list[Named] = []
        self._fresh = 1
        self._naming: object = None

    def stop(self, timeout: float = 2.0) -> None:
        self._basin_gen += 1
        if self._basin_worker is not None:
            self._basin_worker.stop(timeout)

    def clear(self) -> None:
        self.result, self.selected, self._key, self._asked = None, None, None, None
        self._drawn = self._curve = None
        self._basin_key = self._basin_drawn = None
        self._basin_gen += 1
        self.basin_progress = self.basin_counts = None
        self.names = []  # the naming memory stays: a structural edit keeps the names

    def select(self, index: int | None) -> None:
        self.selected = index

    def _take(self, result: AnalysisResult, state: SessionState) -> None:
        """Take a new result: name its points after the last ones (a new scenario starts
        from ``m1``) and keep the selected point selected by name."""
        scenario = state.loaded.path if state.loaded is not None else None
        if scenario != self._naming:
            self._naming, self._named, self._fresh = scenario, [], 1
        chosen = None
        if self.selected is not None and self.selected < len(self.names):
            chosen = self.names[self.selected]
        self.result = result
        points = self.points
        assert state.setup is not None
        lo, hi = (np.asarray(b, dtype=float) for b in state.setup.world.bounds)
        reach = MATCH_REACH * float(np.max(hi - lo))
        self.names, self._fresh = stable_names(self._named, points, reach, self._fresh)
        if result.error is None:  # points that vanish keep their name for a return
            now = [(n, p["kind"], np.asarray(p["position"], dtype=float))
                   for n, p in zip(self.names, points, strict=True)]  # fmt: skip
            gone = [o for o in self._named if o[0] not in self.names]
            self._named = (now + gone)[:_MEMORY]
        self.selected = self.names.index(chosen) if chosen in self.names else None

    # -- per frame ---------------------------------------------------------------

    def update(self, state: SessionState, grid: Any) -> bool:
        """Ask for, take and draw the analysis; True when a new result arrived."""
        if state.setup is None or not state.setup.robots or self.worker is None:
            return False
        key = (state.scene_rev, state.world_rev, state.robot)
        now = time.perf_counter()
        if key != self._key:
            self._key, self._edited = key, now
            self._basin_gen += 1  # the next edit cancels a basin map in progress
        if self._asked != key and now - self._edited >= _SETTLE:
            self._asked, self.busy = key, True
            self.worker.submit(key, analysis_job(self._static_setup(state), state.robot))
        fresh = False
        done = self.worker.take()
        if done is not None and done[0] == self._key:
            self.busy, fresh = False, True
            self._take(done[1], state)
        self._draw(state, grid)
        self._update_basin(state)
        return fresh

    @staticmethod
    def _static_setup(state: SessionState) -> Setup:
        """The edited setup as ``analyze`` sees it (obstacles where they are drawn now)."""
        assert state.setup is not None
        return state.setup

    @property
    def points(self) -> list[dict[str, Any]]:
        return list(self.result.doc.get("stationary_points", [])) if self.result else []

    def _draw(self, state: SessionState, grid: Any) -> None:
        show = bool(state.overlays.get("stationary", True))
        shade = bool(state.overlays.get("attraction", True))
        if state.setup is None:
            return
        lo, hi = (np.asarray(b, dtype=float) for b in state.setup.world.bounds)
        s = Scale(float(np.max(hi - lo)))
        key = (id(self.result), self.selected, show, shade)
        if key != self._drawn:  # glyphs and M: only for a new result or selection
            self._drawn = key
            self.scene.remove_by_name(f"{ROOT}/points")
            self.layout.clear("points")
            if self.result is not None and show:
                if len(self.names) != len(self.points):  # a result set from outside
                    self.names = point_names(self.points)
                for j, (p, name) in enumerate(zip(self.points, self.names, strict=True)):
                    self._glyph(j, p, name, s, state.dim)
            self._draw_region(state, shade, lo, hi)
            self.layout.commit()  # the scene's labels make way in this frame
        curve = (key, id(grid))
        if curve != self._curve:  # the selected level curve follows the field
            self._curve = curve
            self.scene.remove_by_name(f"{ROOT}/selected")
            self._draw_selected(state, grid, s)

    def _glyph(self, j: int, p: dict[str, Any], name: str, s: Scale, dim: int) -> None:
        pos = np.asarray(p["position"], dtype=float)
        xyz = (float(pos[0]), float(pos[1]), float(pos[2]) if dim == 3 else 3.2 * s.height)
        base = f"{ROOT}/points/{j}"
        r = s.marker * (0.75 if self.selected == j else 0.5)
        kind = p["kind"]
        node: Any
        if kind == "local_minimum":
            node = self.scene.add_icosphere(
                base, radius=r, color=COLORS["stationary_min"], subdivisions=2, position=xyz,
                cast_shadow=False,
            )  # fmt: skip
        elif kind == "saddle":
            node = self.scene.add_box(
                base, color=COLORS["stationary_saddle"], dimensions=(1.4 * r, 1.4 * r, 1.4 * r),
                wxyz=(0.9238795, 0.0, 0.0, 0.3826834), position=xyz, cast_shadow=False,
            )  # fmt: skip
        else:
            node = self.scene.add_cylinder(
                base, radius=1.2 * r, height=0.6 * r, color=COLORS["stationary_max"],
                radial_segments=3, wxyz=(0.7071068, 0.7071068, 0.0, 0.0), position=xyz,
                cast_shadow=False,
            )  # fmt: skip
        if not p.get("smooth", True):
            from sandbox.ui.meshes import circle_ring

            self.scene.add_line_segments(
                f"{base}/kink", circle_ring(1.8 * r), COLORS["stationary_min"], thickness=2.0,
                thickness_units="screen",
            )  # fmt: skip
        label = self.scene.add_label(f"{base}/label", name, font_screen_scale=0.7)
        self.layout.track("points", j, label, (xyz[0], xyz[1]), name, r * 1.2, 0.7, POINT_RANK)

        @node.on_click
        def _(event: Any, j: int = j) -> None:
            self.enqueue(c.SelectPoint(j))

    def _draw_selected(self, state: SessionState, grid: Any, s: Scale) -> None:
        if self.selected is None or grid is None or self.selected >= len(self.points):
            return
        p = self.points[self.selected]
        pos = np.asarray(p["position"], dtype=float)
        level = float(p["potential"])
        segs = nearest_curve(grid, "composite", level, pos[:2])
        if len(segs) == 0:
            return
        z = grid.z if grid.z is not None else 0.004 * s.span
        pts = np.concatenate([segs, np.full((len(segs), 2, 1), z)], axis=2)
        self.scene.add_line_segments(
            f"{ROOT}/selected", pts, COLORS["selected"], thickness=3.5, thickness_units="screen"
        )

    def _draw_region(
        self, state: SessionState, shade: bool, lo: np.ndarray, hi: np.ndarray
    ) -> None:
        name = f"{ROOT}/region"
        r = self.result
        if not shade or r is None or r.mask is None or state.dim != 2:
            self.scene.remove_by_name(name)
            return
        img = np.zeros((*r.mask.T.shape, 4), dtype=np.uint8)
        img[..., :3] = COLORS["attraction"]
        img[..., 3] = np.where(r.mask.T, 70, 0)
        self._floor_image(name, img, lo, hi, 0.0005)

    # -- basin map -----------------------------------------------------------------

    def _update_basin(self, state: SessionState) -> None:
        on = bool(state.overlays.get("basin", False))
        name = f"{ROOT}/basin"
        if not on or state.setup is None or state.dim != 2:
            if self._basin_drawn is not None:
                self.scene.remove_by_name(name)
                self._basin_drawn = None
            self.basin_progress = None
            return
        if self._basin_worker is None:
            self._basin_worker = LatestWorker("basin")
        key = (self._key, self._basin_gen)
        if self._basin_key != key and self._asked == self._key and not self.busy:
            self._basin_key = key
            self.basin_progress = 0.0
            self._basin_worker.submit(
                key, self._basin_job(state.setup, state.robot, self._basin_gen)
            )
        done = self._basin_worker.take()
        if done is None or done[0] != self._basin_key or isinstance(done[1], Exception):
            return
        bm = done[1]
        self.basin_progress, self.basin_counts = 1.0, dict(bm.counts)
        from sandbox.sim.batch import LABELS

        palette = np.array([BASIN_COLORS[n] for n in LABELS], dtype=np.uint8)
        img = np.concatenate(
            [palette[bm.labels], np.full((*bm.labels.shape, 1), 110, np.uint8)], axis=2
        )
        lo, hi = (np.asarray(b, dtype=float) for b in state.setup.world.bounds)
        self._floor_image(name, img, lo, hi, 0.0002)
        self._basin_drawn = key

    def _floor_image(
        self, name: str, rows_up: np.ndarray, lo: np.ndarray, hi: np.ndarray, lift: float
    ) -> None:
        """Lay ``rows_up`` (row ``i`` at the ``i``-th smallest y) over the bounds' floor.

        viser's image plane is turned by π about its x axis, so the image's first row
        lies at the plane's −y edge: rows in ascending y need no flip (a flip mirrors
        the picture top to bottom).
        """
        self.scene.add_image(
            name, rows_up, float(hi[0] - lo[0]), float(hi[1] - lo[1]), format="png",
            position=(float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2, lift * float(np.max(hi - lo))),
            cast_shadow=False, receive_shadow=False,
        )  # fmt: skip

    def _basin_job(self, setup: Setup, index: int, gen: int) -> Callable[[], Any]:
        def progress(fraction: float) -> None:
            if self._basin_gen != gen:
                raise _Cancelled
            self.basin_progress = float(fraction)

        def job() -> Any:
            from sandbox.sim.batch import basin_map

            duration = min(float(setup.config.duration), 60.0)
            short = replace(setup, config=replace(setup.config, duration=duration))
            return basin_map(short, robot=index, grid=24, progress=progress)

        return job
