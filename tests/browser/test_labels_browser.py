"""Labels in Chromium at 1400 × 900 ("Ready for a class"): no two label boxes meet on
screen at 0, 25, 50 and 100 % of a run, on the default scenario and on every Ch. 6
scenario; a real drag keeps the stationary points' names.

The labels are drawn by WebGL (no DOM): each box is the layout's label projected with
the browser's camera (:meth:`Tab.to_page`) and sized as viser's client sizes it, from
the page's own font metrics (12 CSS px an em at font scale 1, its background padded by
a fifth of the line height on each axis).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import tests.browser_util as bu
from sandbox.session import commands as c
from sandbox.session.loader import default_path
from sandbox.ui.app import SandboxApp
from tests.browser_util import Tab, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]

ROOT = Path(__file__).resolve().parents[2]
CH6 = sorted((ROOT / "scenarios").glob("ch6_*.json"))
#: viser's label font stack (client/src/label/GlyphAtlas.ts).
FONT = (
    '-apple-system, BlinkMacSystemFont, "Segoe UI", "Roboto", "Helvetica Neue", Arial, sans-serif'
)
Box = tuple[float, float, float, float]


@pytest.fixture(scope="module")
def tab900(browser: Any, app: SandboxApp) -> Iterator[Tab]:
    """A page of its own at the issue's 1400 × 900."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(bu, "VIEWPORT", {"width": 1400, "height": 900})
        t = Tab(browser, app)
    yield t
    t.close()


def measure(tab: Tab, texts: list[str]) -> tuple[float, list[float]]:
    """The line height and the advances of ``texts`` at 16 px (viser's atlas size for
    font scales 0.7-0.9 at a device pixel ratio of 1)."""
    out = tab.page.evaluate(
        """([font, texts]) => {
            const ctx = document.createElement('canvas').getContext('2d');
            ctx.font = '16px ' + font;
            const m = ctx.measureText('Mgj');
            return [m.fontBoundingBoxAscent + m.fontBoundingBoxDescent,
                    texts.map((t) => ctx.measureText(t).width)];
        }""",
        [FONT, texts],
    )
    assert window_dpr(tab) == 1
    return float(out[0]), [float(w) for w in out[1]]


def window_dpr(tab: Tab) -> float:
    return float(tab.page.evaluate("() => window.devicePixelRatio"))


def screen_boxes(tab: Tab) -> dict[object, Box]:
    """Every laid-out label's box in page pixels, and the scale bar's."""
    view = tab.session.view
    assert view is not None
    layout = view.layout
    entries: list[tuple[object, np.ndarray, str, str, float]] = []
    for key, t in list(layout.tracked.items()):
        at = np.asarray(t.point) + np.asarray(t.handle.position[:2])
        entries.append((key, at, t.text, str(t.handle.anchor), t.font_scale))
    lo, hi = (np.asarray(b, float) for b in tab.session.state.setup.world.bounds)
    for key, p in layout.reserved.items():  # the scale bar: top-centre under the bar
        mid = ((p.box[0] + p.box[2]) / 2, p.box[3])
        text = f"{_scale_length(lo, hi):g} m"
        entries.append((key, np.asarray(mid), text, "top-center", 0.9))
    lh, widths = measure(tab, [e[2] for e in entries])
    boxes: dict[object, Box] = {}
    for (key, at, _, anchor, fs), width in zip(entries, widths, strict=True):
        k = 12.0 * fs / 16.0
        pad = 0.2 * lh * k
        w, h = width * k + pad, lh * k + pad
        x, y = tab.to_page(at)
        vert, horiz = anchor.split("-")
        x0 = x if horiz == "left" else x - w if horiz == "right" else x - w / 2
        y0 = y - h if vert == "bottom" else y  # page y grows downwards
        boxes[key] = (x0, y0, x0 + w, y0 + h)
    return boxes


def _scale_length(lo: np.ndarray, hi: np.ndarray) -> float:
    from sandbox.ui.meshes import scale_bar

    return float(scale_bar(lo, hi)[1])


def overlaps(boxes: dict[object, Box]) -> list[tuple[object, object]]:
    items = list(boxes.items())
    return [
        (a, b)
        for i, (a, p) in enumerate(items)
        for b, q in items[i + 1 :]
        if p[0] < q[2] and q[0] < p[2] and p[1] < q[3] and q[1] < p[3]
    ]


def settle(tab: Tab) -> None:
    """Wait for the analysis and two more frames (the layout committed)."""
    s = tab.session
    a = s.analysis
    wait_for(lambda: a is not None and a.result is not None and not a.busy, 120, "analysis")
    frames = s.frames
    wait_for(lambda: s.frames > frames + 2, what="frames")


def step_to(tab: Tab, fraction: float) -> None:
    s = tab.session
    st = s.state
    cfg = st.setup.config
    total = max(1, math.ceil(float(cfg.duration) / float(cfg.dt) - 1e-9))
    want = round(fraction * total)
    done = round(st.sim.t / float(cfg.dt))
    if want > done and not st.sim.done():
        s.put(c.Step(count=want - done))
        wait_for(lambda: round(st.sim.t / float(cfg.dt)) >= want or st.sim.done(), what="steps")
    frames = s.frames
    wait_for(lambda: s.frames > frames + 2, what="frames after the steps")


@pytest.mark.parametrize("path", [default_path(), *CH6], ids=lambda p: Path(p).stem)
def test_no_two_labels_meet_on_screen_during_a_run(tab900: Tab, path: Path) -> None:
    tab900.load(path)
    settle(tab900)
    seen = 0
    for fraction in (0.0, 0.25, 0.5, 1.0):
        step_to(tab900, fraction)
        boxes = screen_boxes(tab900)
        assert overlaps(boxes) == [], (Path(path).stem, fraction)
        n_robots = len(tab900.session.view.robots)
        assert len(boxes) >= n_robots + 1
        seen += len(boxes)
    assert seen >= 4 * 2


def table_rows(tab: Tab) -> list[list[str]]:
    rows = []
    for tr in tab.page.locator("table tr").all():
        cells = [cell.inner_text().strip() for cell in tr.locator("td").all()]
        if len(cells) == 5 and re.fullmatch(r"▶?[msM]\d+", cells[0]):
            rows.append(cells)
    return rows


def _row_point(row: list[str]) -> tuple[str, str, np.ndarray]:
    pos = np.array([float(v) for v in row[2].strip("()").split(",")])
    return row[0].lstrip("▶"), row[1], pos


def test_a_real_drag_keeps_the_points_names(tab900: Tab) -> None:
    path = default_path()
    assert path is not None
    tab900.load(path)
    settle(tab900)
    s = tab900.session
    wait_for(lambda: len(table_rows(tab900)) == len(s.analysis.points) > 0, 30, "the table")
    before = [_row_point(r) for r in table_rows(tab900)]
    world = s.state.setup.world
    j = next(k for k, o in enumerate(world.obstacles) if o.id == "round_e")
    ref = np.asarray(world.obstacles[j].shape.reference, float)
    rev = s.state.world_rev
    tab900.drag(tab900.to_page(ref), (12.0, 8.0))
    wait_for(lambda: s.state.world_rev > rev, what="the drag")
    moved = np.asarray(s.state.setup.world.obstacles[j].shape.reference, float)
    assert 0.05 < float(np.linalg.norm(moved - ref)) < 3.0
    result = s.analysis.result
    wait_for(lambda: s.analysis.result is not result and not s.analysis.busy, 120, "re-analysis")
    names = s.analysis.names
    wait_for(lambda: [r[0].lstrip("▶") for r in table_rows(tab900)] == names, 30, "new table")
    after = [_row_point(r) for r in table_rows(tab900)]
    kept = 0
    for name, kind, at in before:
        same = [n for n, k, p in after if k == kind and np.linalg.norm(p - at) < 0.05]
        if same:
            assert same == [name], (name, same)
            kept += 1
    assert kept >= len(before) - 3 and kept >= 10
    # The scene's point labels read the table's names.
    layout = s.view.layout
    drawn = [layout.tracked[("points", k)].text for k in range(len(names))]
    assert drawn == names
