"""Stationary points keep their names across edits ("Ready for a class"): "look at m2"
still means the same point after an obstacle is dragged; the panel's table and the
scene's labels read the same names."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any
from unittest.mock import MagicMock

import numpy as np

from sandbox.session import commands as c
from sandbox.session.loader import default_path, load
from sandbox.session.state import SessionState
from sandbox.ui.analysisview import AnalysisView, analysis_job, point_names, stable_names
from sandbox.ui.teach import AnalysisPanel
from tests.ui.test_ui_labels import labelled_scene


def _pt(kind: str, x: float, y: float) -> dict[str, Any]:
    return {"kind": kind, "position": [x, y]}


def test_names_follow_positions_and_kinds_not_the_order() -> None:
    first = [_pt("local_minimum", 0, 0), _pt("saddle", 5, 0), _pt("local_minimum", 9, 9)]
    names, fresh = stable_names([], first, 1.0, 1)
    assert names == point_names(first) == ["m1", "s2", "m3"] and fresh == 4
    old = [
        (n, p["kind"], np.asarray(p["position"], float)) for n, p in zip(names, first, strict=True)
    ]
    # The same points listed in another order, moved a little; one new saddle; a saddle
    # where the first minimum was (another kind: not m1) and m1 moved away.
    again = [
        _pt("local_minimum", 9.2, 9.1),
        _pt("saddle", 0.1, 0.0),
        _pt("saddle", 5.3, -0.2),
        _pt("local_maximum", 20, 20),
    ]
    names, fresh = stable_names(old, again, 1.0, fresh)
    assert names == ["m3", "s4", "s2", "M5"] and fresh == 6
    # Two candidates for one name: the closer takes it, the other gets a fresh number.
    names, fresh = stable_names(old, [_pt("saddle", 5.5, 0), _pt("saddle", 5.1, 0)], 1.0, 6)
    assert names == ["s6", "s2"] and fresh == 7


def _nearest(points: list[dict[str, Any]], kind: str, at: np.ndarray) -> tuple[int, float]:
    d = [
        (float(np.linalg.norm(np.asarray(p["position"]) - at)), j)
        for j, p in enumerate(points)
        if p["kind"] == kind
    ]
    dist, j = min(d)
    return j, dist


def _panel() -> AnalysisPanel:
    gui = MagicMock()
    gui.add_markdown.side_effect = lambda text="", **kw: SimpleNamespace(content=text)
    gui.add_dropdown.return_value = SimpleNamespace(options=["—"], value="—", on_update=lambda f: f)
    return AnalysisPanel(gui, lambda cmd: None)


def test_a_drag_keeps_the_names_of_the_points_it_does_not_make_or_remove() -> None:
    path = default_path()
    assert path is not None
    state = SessionState([], load(Path(path)))
    scene, labels = labelled_scene()
    view = AnalysisView(scene, None, lambda cmd: None)
    panel = _panel()
    assert state.setup is not None
    view._take(analysis_job(state.setup, 0)(), state)
    before = [
        (n, p["kind"], np.asarray(p["position"], float))
        for n, p in zip(view.names, view.points, strict=True)
    ]
    assert [n for n, _, _ in before] == point_names(view.points)
    view.select(1)  # "look at m2"
    chosen = view.names[1]
    # A small drag of the round obstacle east of the wall (and its end).
    j = next(k for k, o in enumerate(state.setup.world.obstacles) if o.id == "round_e")
    ref = np.asarray(state.setup.world.obstacles[j].shape.reference, float)
    for step in (0.2, 0.4, 0.6):
        state.apply(c.MoveObstacle(j, (ref[0] + step, ref[1] - step / 2), step == 0.6))
    view._take(analysis_job(state.setup, 0)(), state)
    pts, names = view.points, view.names
    assert len(names) == len(set(names)) == len(pts) >= len(before) - 2
    kept = 0
    for name, kind, at in before:
        k, dist = _nearest(pts, kind, at)
        if dist < 0.05:  # the same point, barely moved: the same name
            assert names[k] == name, (name, names[k])
            kept += 1
    assert kept >= len(before) - 3
    numbers = {int(n[1:]) for n, _, _ in before}
    for n in set(names) - {n for n, _, _ in before}:
        assert int(n[1:]) > max(numbers)  # a new point: a fresh number
    assert view.selected is not None and view.names[view.selected] == chosen
    # The table and the scene's labels read the same names.
    panel.sync(view)
    assert panel._names == names
    rows = [r.split("|")[1].strip().lstrip("▶") for r in panel.points.content.splitlines()[2:]]
    assert rows == names
    view._draw(state, None)
    drawn = [labels[f"/sandbox/analysis/points/{k}/label"].text for k in range(len(pts))]
    assert drawn == names
