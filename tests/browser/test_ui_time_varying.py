"""Chapter 3 in the browser: switch the default scenario to ``time_varying`` and
watch the virtual goal qd move (issue #10)."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.controllers import CONTROLLERS
from tests.browser_util import Tab, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]


def _virtual_goal(tab: Tab) -> np.ndarray | None:
    tel = tab.session.state.telemetry_of(0)
    if tel is None:
        return None
    telemetry, k = tel
    points = telemetry.points  # type: ignore[attr-defined]
    if "virtual_goal" not in points:
        return None
    return np.array(points["virtual_goal"][k], dtype=float)


def test_time_varying_is_offered_and_its_virtual_goal_moves(tab: Tab):
    assert "time_varying" in CONTROLLERS
    assert "time_varying" in tab.options("Controller")
    tab.choose("Controller", "time_varying")
    state = tab.session.state
    wait_for(lambda: state.controller_kind() == "time_varying", what="controller change")
    assert all(r.controller.kind == "time_varying" for r in state.setup.robots)
    tab.click("Play")
    wait_for(lambda: _virtual_goal(tab) is not None, what="the virtual goal")
    first = _virtual_goal(tab)
    t0 = state.sim.t
    wait_for(lambda: state.sim.t > t0 + 1.0, timeout=60, what="a simulated second")
    later = _virtual_goal(tab)
    assert first is not None and later is not None
    assert np.all(np.isfinite(later))
    assert np.linalg.norm(later - first) > 0.1  # qd runs ahead of the robot (3.2.13)
    # The scene shows it: the marker node of robot 0's virtual goal follows qd.
    marker = tab.session.view.tracks.nodes["0/virtual_goal"]
    wait_for(lambda: marker.visible, what="the virtual-goal marker")
    wait_for(
        lambda: np.linalg.norm(np.asarray(marker.position)[:2] - first[:2]) > 0.05,
        what="the virtual-goal marker to move",
    )
    # The virtual circle of radius Ds (3.2.12) is drawn about qd (its spec's CircleAbout).
    ds = state.setup.robots[0].controller_params.Ds  # type: ignore[attr-defined]
    ring = tab.session.view.tracks.nodes["0/circle/virtual_goal"]
    radii = np.linalg.norm(np.asarray(ring.points, dtype=float)[:, :, :2], axis=2)
    np.testing.assert_allclose(radii, ds, rtol=1e-6)
    tab.click("Pause")
