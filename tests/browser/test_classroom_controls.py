"""Ready for a class, in Chromium, on the default scenario (``ch2_escape_2d``: three
switching double integrators, 90 s).

- a change of controller after a run restarts it at t = 0 from the start state, and
  says so (before: the robots stayed where pfm had trapped them, t at 90 s, and Play
  advanced 0.02 s before "finished");
- the status line counts the robots at their goal when none, some and all are there
  (a ✓ only for all) and names the robot whose stage it shows;
- the Controller dropdown offers only the controllers double integrators can run, and
  names the one it leaves out (polar) with the reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.core.controllers import CONTROLLERS
from sandbox.ui.panel import controller_options
from tests.browser_util import Tab, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]


def status(tab: Tab) -> str:
    """The status line as the page shows it (its first line: no events)."""
    return str(tab.session.panel.status.content).split("\n\n")[0]  # type: ignore[union-attr]


def page_has(tab: Tab, text: str) -> bool:
    return text in tab.page.inner_text("body")


def reached(tab: Tab) -> int:
    return int(np.count_nonzero(np.isfinite(tab.session.state.sim.time_to_goal)))


def run_to_the_end(tab: Tab) -> None:
    """Play at 100× until the run is finished (time up, or every robot at rest)."""
    tab.choose("Speed", "100×")
    wait_for(lambda: tab.session.state.speed == 100.0, what="100×")
    tab.click("Play")
    wait_for(lambda: tab.session.state.finished, timeout=300, what="the end of the run")


@pytest.fixture
def at_speed_one(tab: Tab):
    """The shared page back at 1× afterwards (restore keeps the speed)."""
    yield tab
    tab.choose("Speed", "1×")
    wait_for(lambda: tab.session.state.speed == 1.0, what="1×")


def test_a_controller_change_after_a_run_restarts_at_t0(at_speed_one: Tab):
    tab = at_speed_one
    state = tab.session.state
    tab.choose("Controller", "pfm")
    wait_for(lambda: state.controller_kind() == "pfm", what="pfm")
    run_to_the_end(tab)
    assert state.sim.t >= 90.0 - 1e-9  # pfm traps some robots: the run lasts its 90 s
    wait_for(lambda: page_has(tab, "■ finished"), what="finished on the page")
    trapped = state.sim.positions()
    starts = np.array([r.x0[:2] for r in state.setup.robots])
    assert np.linalg.norm(trapped - starts, axis=1).min() > 1.0
    tab.choose("Controller", "time_varying")
    wait_for(lambda: state.controller_kind() == "time_varying", what="time_varying")
    assert state.sim.t == 0.0 and not state.finished
    np.testing.assert_array_equal(state.sim.positions(), starts)
    tab.page.get_by_text(
        "restarted at t = 0: the controller changed from pfm to time_varying"
    ).wait_for()
    wait_for(lambda: status(tab).startswith("**t = 0.00 s** · ❚❚ paused"), what="t = 0")
    wait_for(lambda: page_has(tab, "t = 0.00 s"), what="t = 0 on the page")
    # Play now runs the new law from the start, not one step to "finished".
    tab.choose("Speed", "1×")
    tab.click("Play")
    wait_for(lambda: state.sim.t > 0.5, what="half a simulated second")
    assert not state.finished and state.playing
    tab.click("Pause")


def test_status_line_with_none_some_and_all_robots_at_the_goal(at_speed_one: Tab):
    tab = at_speed_one
    state = tab.session.state
    assert state.controller_kind() == "switching" and reached(tab) == 0
    wait_for(lambda: page_has(tab, "0/3 reached"), what="0/3 on the page")
    assert "✓" not in status(tab)
    tab.click("Step")
    wait_for(lambda: state.sim.t > 0.0, what="one step")
    wait_for(lambda: page_has(tab, "r1: stage A"), what="the stage named by its robot")
    # Switching escapes every trap (§2.4): r2, r3 and r1 arrive at t ≈ 34.6, 36.8 and
    # 62.6 s, so a pause after the first arrival, at 5×, leaves one or two there.
    tab.choose("Speed", "5×")
    tab.click("Play")
    wait_for(lambda: reached(tab) >= 1, timeout=300, what="a first robot at its goal")
    tab.click("Pause")
    wait_for(lambda: not state.playing, what="paused")
    some = reached(tab)
    assert 1 <= some < 3, some  # the robots reach their goals seconds apart
    wait_for(lambda: page_has(tab, f"{some}/3 reached"), what=f"{some}/3 on the page")
    assert "✓" not in status(tab)
    run_to_the_end(tab)
    assert reached(tab) == 3
    wait_for(lambda: page_has(tab, "✓ 3/3 reached"), what="✓ 3/3 on the page")


def test_controller_dropdown_on_double_integrators_leaves_polar_out_with_its_reason(tab: Tab):
    state = tab.session.state
    assert {r.model.kind for r in state.setup.robots} == {"double_integrator"}
    options = tab.options("Controller")
    assert "polar" in CONTROLLERS and "polar" not in options
    assert options == controller_options(state.setup) == [k for k in CONTROLLERS if k != "polar"]
    assert page_has(tab, "Not offered for these robots")
    assert page_has(
        tab,
        "polar: robot r1: controller 'polar' outputs twist commands, which the "
        "'double_integrator' model cannot execute",
    )
