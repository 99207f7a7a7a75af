"""Scene labels never overlap (issue #11, and "Ready for a class"): as the views place
them, at any time of a run, read back from what the views wrote to the label handles."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any
from unittest.mock import MagicMock

import numpy as np
import pytest

from sandbox.session import commands as c
from sandbox.session.loader import default_path, load
from sandbox.session.state import SessionState
from sandbox.ui.analysisview import AnalysisResult, AnalysisView
from sandbox.ui.labels import LabelLayout, Placement
from sandbox.ui.scene import SceneView

ROOT = Path(__file__).resolve().parents[2]
REGRESSION = ROOT / "tests" / "data" / "regression"
CH6 = sorted((ROOT / "scenarios").glob("ch6_*.json"))
_SIGNS = {
    "bottom-left": (1, 1),
    "top-left": (1, -1),
    "bottom-right": (-1, 1),
    "top-right": (-1, -1),
}


def labelled_scene() -> tuple[MagicMock, dict[str, SimpleNamespace]]:
    """A mock scene whose ``add_label`` returns a fresh handle per call (by name)."""
    scene = MagicMock()
    labels: dict[str, SimpleNamespace] = {}

    def add_label(name: str, text: str, **kw: Any) -> SimpleNamespace:
        h = SimpleNamespace(
            name=name, text=text, position=kw.get("position", (0.0, 0.0, 0.0)),
            anchor=kw.get("anchor", "top-left"), visible=True, remove=lambda: None,
        )  # fmt: skip
        labels[name] = h
        return h

    scene.add_label.side_effect = add_label
    return scene, labels


class Run:
    """A session on ``path`` drawn by the scene and analysis views into a mock scene."""

    def __init__(self, path: Path) -> None:
        self.state = SessionState([], load(path))
        self.scene, self.labels = labelled_scene()
        self.view = SceneView(self.scene, lambda cmd: None)
        self.view.build(self.state)
        self.analysis = AnalysisView(self.scene, None, lambda cmd: None, self.view.layout)
        # ``analyze --json`` of the scenario, as pinned by test_regression.
        doc = json.loads((REGRESSION / f"analyze_{path.stem}.json").read_text())
        self.analysis.result = AnalysisResult(doc, None, None, 0.0)
        self.frame()

    def frame(self) -> None:
        self.view.update(self.state)
        self.analysis._draw(self.state, None)

    def steps(self) -> int:
        cfg = self.state.setup.config  # type: ignore[union-attr]
        return max(1, math.ceil(float(cfg.duration) / float(cfg.dt) - 1e-9))


def written_boxes(layout: LabelLayout) -> dict[object, tuple[float, float, float, float]]:
    """Every tracked label's box as its handle says (its point + the written offset and
    anchor), and the reserved boxes."""
    boxes: dict[object, tuple[float, float, float, float]] = {
        k: p.box for k, p in layout.reserved.items()
    }
    for key, t in layout.tracked.items():
        ox, oy = t.handle.position[0], t.handle.position[1]
        sx, sy = _SIGNS[t.handle.anchor]
        w, h = layout.size(t.text, t.font_scale)
        x, y = t.point[0] + ox, t.point[1] + oy
        xs, ys = sorted((x, x + sx * w)), sorted((y, y + sy * h))
        boxes[key] = (xs[0], ys[0], xs[1], ys[1])
    return boxes


def overlapping(boxes: dict[object, tuple[float, float, float, float]]) -> list[tuple]:
    items = list(boxes.items())
    eps = 1e-12
    return [
        (a, b)
        for i, (a, p) in enumerate(items)
        for b, q in items[i + 1 :]
        if p[0] < q[2] - eps and q[0] < p[2] - eps and p[1] < q[3] - eps and q[1] < p[3] - eps
    ]


def check(run: Run, when: str) -> int:
    """No two label boxes meet, every shown label is laid out; the labels checked."""
    layout = run.view.layout
    boxes = written_boxes(layout)
    assert overlapping(boxes) == [], when
    for key in layout.tracked:
        assert np.allclose(boxes[key], layout.placed[key].box, atol=1e-9), (when, key)
    tracked = {id(t.handle) for t in layout.tracked.values()}
    shown = run.view.tracks._shown
    for name, h in run.labels.items():
        if name.endswith("/scale/label"):
            continue
        if name.startswith("/sandbox/telemetry/"):
            key = name.removeprefix("/sandbox/telemetry/").removesuffix("/label")
            if not shown.get(key, False):
                continue
        assert id(h) in tracked, (when, name)
    return len(boxes)


@pytest.mark.parametrize("path", [default_path(), *CH6], ids=lambda p: Path(p).stem)
def test_labels_do_not_overlap_at_any_time_of_a_run(path: Path) -> None:
    run = Run(Path(path))
    total = run.steps()
    checkpoints = {0: "0 %", total // 4: "25 %", total // 2: "50 %", total: "100 %"}
    counted = {"0 %": check(run, "0 %")}
    n_points = len(run.analysis.points)
    assert sum(1 for g, _ in run.view.layout.tracked if g == "points") == n_points
    done, chunk = 0, max(1, total // 100)  # a frame every 1 % of the run
    while done < total and not run.state.sim.done():  # type: ignore[union-attr]
        k = min(chunk, total - done, *(s - done for s in checkpoints if s > done))
        run.state.apply(c.Step(count=k))
        done += k
        run.frame()
        assert run.view.layout.overlaps() == [], done
        if done in checkpoints:
            counted[checkpoints[done]] = check(run, checkpoints[done])
    counted["end"] = check(run, "end")
    # Robots, the target(s) and the points at least; the telemetry markers on top.
    robots = len(run.view.robots)
    assert min(counted.values()) >= robots + len(run.view.targets) + n_points
    assert {k for g, k in run.view.layout.tracked if g == "scene"} >= {
        ("robot", i) for i in range(robots)
    }


def test_a_frame_where_nothing_moved_writes_no_label() -> None:
    path = default_path()
    assert path is not None
    run = Run(path)
    run.state.apply(c.Step(count=20))
    run.frame()
    layout = run.view.layout
    writes = layout.writes
    assert not layout.dirty
    handles = [t.handle for t in layout.tracked.values()]
    before = [(tuple(h.position), h.anchor) for h in handles]
    for _ in range(5):
        run.frame()
    assert layout.writes == writes and not layout.dirty
    assert [(tuple(h.position), h.anchor) for h in handles] == before
    # A step moves the robot: its label is laid out again where the robot is now.
    robot = layout.tracked[("scene", ("robot", 0))]
    run.state.apply(c.Step(count=1))
    run.frame()
    pos = run.state.sim.positions()[0]  # type: ignore[union-attr]
    assert robot.point == (float(pos[0]), float(pos[1]))
    assert not layout.dirty and overlapping(written_boxes(layout)) == []


def test_the_replay_caption_and_clock_do_not_meet() -> None:
    from sandbox.ui.replay import _captions

    path = default_path()
    assert path is not None
    run = Run(path)
    caption = "A very long scenario title for a narrow scene · switching · 10× real time" * 2
    left, right = _captions(run.view, run.state.setup, caption, "t = 120.0 s")  # type: ignore[arg-type]
    run.frame()
    layout = run.view.layout
    assert {("replay", "caption"), ("replay", "clock")} <= set(layout.reserved)
    assert overlapping(written_boxes(layout)) == []
    assert right[1] > left[1]  # the clock went up a row: the caption is wider than the scene


def test_the_greedy_placement_moves_a_label_off_an_occupied_corner() -> None:
    layout = LabelLayout(em=1.0)
    first = layout.place("a", 1, (0.0, 0.0), "saddle s1", gap=0.5)
    second = layout.place("a", 2, (0.1, 0.1), "saddle s2", gap=0.5)
    assert first.anchor == "bottom-left" and second.anchor != "bottom-left"
    # Many labels on one point: each still finds a free box.
    for k in range(40):
        layout.place("b", k, (0.0, 0.0), f"label {k}", gap=0.5)
    assert layout.overlaps() == []
    # A label keeps its previous corner while that corner is free.
    kept = layout.place(
        "c", 0, (50.0, 50.0), "m1", 0.5, prefer=Placement((0, 0), "top-right", (0, 0, 0, 0))
    )
    assert kept.anchor == "top-right" and kept.ring == 0
