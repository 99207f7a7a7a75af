"""Scene labels never overlap (issue #11): the default scenario's, as the views place them."""

from __future__ import annotations

import json
from pathlib import Path
from unittest.mock import MagicMock

from sandbox.session.loader import default_path, load
from sandbox.session.state import SessionState
from sandbox.ui.analysisview import AnalysisResult, AnalysisView
from sandbox.ui.labels import LabelLayout
from sandbox.ui.scene import SceneView

REGRESSION = Path(__file__).resolve().parents[1] / "data" / "regression"


def test_the_default_scenario_labels_do_not_overlap():
    path = default_path()
    assert path is not None
    state = SessionState([], load(path))
    view = SceneView(MagicMock(), lambda cmd: None)
    view.build(state)
    # ``analyze --json`` of the scenario, as pinned by test_regression (which checks
    # the command's stationary points against this file for every shipped scenario).
    doc = json.loads((REGRESSION / f"analyze_{path.stem}.json").read_text())
    analysis = AnalysisView(MagicMock(), None, lambda cmd: None, view.layout)
    analysis.result = AnalysisResult(doc, None, None, 0.0)
    analysis._draw(state, None)
    placed = view.layout.placed
    n_points = len(doc["stationary_points"])
    assert n_points >= 3
    assert sum(1 for g, _ in placed if g == "points") == n_points
    assert {k for g, k in placed if g == "scene"} >= {"scale", ("robot", 0)}
    assert view.layout.overlaps() == []


def test_the_greedy_placement_moves_a_label_off_an_occupied_corner():
    layout = LabelLayout(em=1.0)
    first = layout.place("a", 1, (0.0, 0.0), "saddle s1", gap=0.5)
    second = layout.place("a", 2, (0.1, 0.1), "saddle s2", gap=0.5)
    assert first.anchor == "bottom-left" and second.anchor != "bottom-left"
    # Many labels on one point: each still finds a free box.
    for k in range(40):
        layout.place("b", k, (0.0, 0.0), f"label {k}", gap=0.5)
    assert layout.overlaps() == []
