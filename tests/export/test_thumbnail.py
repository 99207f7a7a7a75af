"""The gallery thumbnails (sandbox/export/thumbnail.py) are framed as the browser frames
the scene when it opens (sandbox/report/framing.py), a scenario's ``view`` included."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from sandbox.export.thumbnail import ASPECTS, VIEW_ASPECT, _rgb, thumbnail_frame, thumbnail_svg
from sandbox.report.framing import scene_frame
from sandbox.report.style import ROBOT_COLORS, tint
from sandbox.scenario import View, load_scenario
from sandbox.sim.engine import Setup
from sandbox.sim.setup import setup_from_scenario

ROOT = Path(__file__).resolve().parents[2]
SVG = "{http://www.w3.org/2000/svg}"


def picture(name: str, view: View | None = None) -> tuple[Setup, ET.Element]:
    setup = setup_from_scenario(load_scenario(ROOT / "scenarios" / f"{name}.json"))
    trails = [np.array([r.x0[:2], r.x0[:2] + 1.0]) for r in setup.robots]
    return setup, ET.fromstring(thumbnail_svg(setup, trails, width=320, view=view))


def start_rings(root: ET.Element, n: int) -> np.ndarray:
    """Pixel centres of the robots' start rings (the unfilled circles before the goal's)."""
    rings = [c for c in root.iter(f"{SVG}circle") if c.get("fill") == "none"]
    # targets draw a ring first (goal colour), then the robots their start rings
    robots = [c for c in rings if c.get("stroke") != "#169646"][:n]
    return np.array([[float(c.get("cx", "nan")), float(c.get("cy", "nan"))] for c in robots])


def test_a_view_frames_the_picture_width_metres_across() -> None:
    _, root = picture("ch6_fig6_6_formation", View(center=(1850.0, -1000.0), width=400.0))
    width, height = int(root.get("width", "0")), int(root.get("height", "0"))
    assert width == 320 and height == round(320 / VIEW_ASPECT)
    px = start_rings(root, 3)
    # a1 (1850, -960), a2 (1930, -1040), a3 (1770, -1040); 320 px for 400 m
    k = 320 / 400
    assert px[0] == pytest.approx([160.0, height / 2 - 40 * k], abs=0.11)
    assert px[1] == pytest.approx([160.0 + 80 * k, height / 2 + 40 * k], abs=0.11)
    assert px[2] == pytest.approx([160.0 - 80 * k, height / 2 + 40 * k], abs=0.11)


def test_without_a_view_the_picture_is_the_automatic_frame() -> None:
    setup, root = picture("ch4_fig4_7_static")
    frame, (lo, hi) = thumbnail_frame(setup)
    assert frame == scene_frame(setup)
    f_lo, f_hi = frame.lo[:2], frame.hi[:2]
    assert np.all(lo <= f_lo + 1e-9) and np.all(hi >= f_hi - 1e-9)
    width, height = int(root.get("width", "0")), int(root.get("height", "0"))
    assert width / height == pytest.approx((hi - lo)[0] / (hi - lo)[1], rel=0.01)
    # the start (1, 1) at its place in the picture
    k = 320 / float(hi[0] - lo[0])
    (ring,) = start_rings(root, 1)
    assert ring == pytest.approx([(1 - lo[0]) * k, (hi[1] - 1) * k], abs=0.11)


def test_the_agents_of_ch6_are_in_the_picture_and_not_a_sliver() -> None:
    for name in ("ch6_fig6_5_single", "ch6_fig6_6_formation", "ch6_fig6_9_moving"):
        for view in (View(center=(1850.0, -1000.0), width=400.0), None):
            if name == "ch6_fig6_5_single" and view is not None:
                view = View(center=(7000.0, -1000.0), width=400.0)
            setup, root = picture(name, view)
            width, height = int(root.get("width", "0")), int(root.get("height", "0"))
            assert ASPECTS[0] <= width / height <= ASPECTS[1], (name, width, height)
            px = start_rings(root, len(setup.robots))
            assert len(px) == len(setup.robots)
            assert np.all(px > 10) and np.all(px[:, 0] < width - 10), (name, px)
            assert np.all(px[:, 1] < height - 10), (name, px)


def test_a_robot_is_drawn_at_its_size_when_that_is_larger_than_a_dot() -> None:
    setup, root = picture("ch4_fig4_7_static")
    _, (lo, hi) = thumbnail_frame(setup)
    start = _rgb(tint(ROBOT_COLORS[0], 0.3))
    (ring,) = [c for c in root.iter(f"{SVG}circle") if c.get("stroke") == start]
    # ch4: a 1-m vehicle in a 30.8-m frame, 320 px wide: 10.4 px, more than the 3.5-px dot
    assert float(hi[0] - lo[0]) == pytest.approx(27.0 * 1.14)
    assert float(ring.get("r", "0")) == pytest.approx(320 / float(hi[0] - lo[0]), abs=0.051)
