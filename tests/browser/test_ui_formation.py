"""Chapter 6 in the browser: the formation scenario shows each agent's slot and the
links of S(t), and the links change when the schedule switches (issue #14).

The tab opens a copy of scenario B whose schedule switches at t = 2 s (agent a1
hears the leader, a2 and a3 before, only a2 after).  ``SCREENSHOT_DIR`` set: the
canvas is saved there before and after the switch.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from sandbox.ui.app import SandboxApp
from sandbox.ui.tab import frame_camera
from tests.browser_util import Tab, free_port, require_browser, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "ch6_fig6_6_formation.json"
BEFORE = [["a1", "leader"], ["a1", "a2"], ["a1", "a3"]]
AFTER = [["a2", "leader"], ["a2", "a1"], ["a2", "a3"]]


@pytest.fixture(scope="module")
def formation_app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[SandboxApp]:
    require_browser()
    doc = json.loads(SCENARIO.read_text())
    doc["name"] = "ch6-switch-test"
    doc["formation"]["schedule"] = {
        "kind": "timed",
        "graphs": [{"t": 0, "edges": BEFORE}, {"t": 2, "edges": AFTER}],
    }
    path = tmp_path_factory.mktemp("ch6") / "ch6_switch.json"
    path.write_text(json.dumps(doc))
    app = SandboxApp(path, port=free_port()).start()
    yield app
    app.stop()


@pytest.fixture
def tab(browser, formation_app):
    t = Tab(browser, formation_app)
    yield t
    t.close()


def _links(tab: Tab) -> int | None:
    """Robot a1's drawn links: the non-degenerate segments of its node."""
    node = tab.session.view.tracks.nodes.get("0/links/links")
    if node is None or not node.visible:
        return None
    pts = np.asarray(node.points, dtype=float)
    return int(np.count_nonzero(np.linalg.norm(pts[:, 1] - pts[:, 0], axis=1) > 1e-6))


def _shot(tab: Tab, name: str) -> None:
    """The whole page, then a close-up of the team (``SCREENSHOT_DIR`` only)."""
    folder = os.environ.get("SCREENSHOT_DIR")
    if not folder:
        return
    tab.page.screenshot(path=str(Path(folder) / name))
    centre = tab.session.state.sim.positions().mean(axis=0)
    frame_camera(tab.session.client, (centre - 150.0, centre + 150.0))
    tab.page.wait_for_timeout(1500)
    tab.page.screenshot(path=str(Path(folder) / name.replace(".png", "_close.png")))


def test_the_graph_and_the_slots_are_drawn_and_the_links_switch(tab: Tab) -> None:
    state = tab.session.state
    assert state.setup is not None
    assert [r.controller.kind for r in state.setup.robots] == ["formation"] * 3
    tab.click("Step")
    wait_for(lambda: _links(tab) == 3, timeout=60, what="a1's three links before the switch")
    nodes = tab.session.view.tracks.nodes
    for i in range(3):
        wait_for(
            lambda i=i: f"{i}/slot" in nodes and nodes[f"{i}/slot"].visible,
            what=f"agent {i}'s slot marker",
        )
    _shot(tab, "ch6_before_switch.png")
    tab.click("Play")
    wait_for(lambda: state.sim.t > 2.5, timeout=90, what="the switch at t = 2 s")
    wait_for(lambda: _links(tab) == 1, timeout=30, what="a1's one link after the switch")
    tab.click("Pause")
    tel = state.telemetry_of(0)
    assert tel is not None and tel[0].scalars["graph"][tel[1]] == 1.0  # type: ignore[attr-defined]
    _shot(tab, "ch6_after_switch.png")
