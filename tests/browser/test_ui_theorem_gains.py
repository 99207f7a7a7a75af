"""Issue #11 in Chromium: the "Theorem gains" button, and a k2 change flipping a condition."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from tests.browser_util import Tab, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]
ROOT = Path(__file__).resolve().parents[2]


def analysed(tab: Tab, timeout: float = 120.0) -> None:
    a = tab.session.analysis
    wait_for(lambda: a.result is not None and not a.busy, timeout=timeout, what="the analysis")
    tab.page.wait_for_timeout(600)  # the panel text reaches the page


def condition_line(tab: Tab, statement: str) -> str:
    lines = tab.page.inner_text("body").splitlines()
    for i, ln in enumerate(lines):
        if statement in ln:
            return ln + "\n" + (lines[i + 1] if i + 1 < len(lines) else "")
    raise AssertionError(f"no condition line with {statement!r}")


def test_theorem_gains_apply_5322_on_a_polar_scenario(tab: Tab, monkeypatch):
    t = tab  # the session's page, on Fig. 5.5 as a page opened on it starts
    t.load(ROOT / "scenarios" / "ch5_fig5_5_detour.json")
    analysed(t)
    wait_for(lambda: "ko·π + (v̄r + voi)" in t.page.inner_text("body"), what="Ch. 5's analysis")
    before = condition_line(t, "ko·π + (v̄r + voi)")
    assert before.startswith("✗") and "29.81" in before
    reports: list[str] = []
    real = t.session.state.notify
    monkeypatch.setattr(t.session.state, "notify", lambda n: (reports.append(n.body), real(n)))
    t.click("Theorem gains")
    params = lambda: t.session.state.setup.robots[0].controller_params  # noqa: E731
    wait_for(lambda: params().ko != 3 * math.pi, what="the designed gains")
    # (5.3.22) with v̄r = 0.2 m/s, ω̄r = 6 rad/s, voi = 0 (Fig. 5.5's static obstacle).
    assert params().ko == pytest.approx(6.0 / (2 * math.pi))  # 0.9549
    assert params().Do == pytest.approx((2 + 2 * math.pi * math.log(3)) * 0.2 / 6.0)  # 0.2968
    assert params().k == pytest.approx(3 * math.pi) and params().D == 0.1  # not part of it
    wait_for(lambda: reports, what="the report")
    assert "ko = 0.9549, Do = 0.2968" in reports[-1]
    assert "✓ Ch. 5, Theorem 5.3.2 (5.3.20)" in reports[-1]
    t.page.get_by_text("Theorem gains").first.wait_for()
    analysed(t)
    wait_for(
        lambda: "0.06667" in condition_line(t, "Do − (ln 3/ko)(v̄r + voi) > 0"), what="(5.3.20)"
    )
    assert condition_line(t, "Do − (ln 3/ko)(v̄r + voi) > 0").startswith("✓")
    # The thesis's example puts (5.3.21) exactly on its bound: ω̄r/2 + ω̄r/2 = ω̄r.
    after = condition_line(t, "ko·π + (v̄r + voi)")
    assert "= 6 ≥ ω̄r = 6" in after


def test_a_k2_change_flips_lemma_231_2(tab: Tab):
    # Default scenario (ch2_escape_2d).  With k1 = 0.001, V(t0) = 1.431: k2 = 10 gives
    # Fa + Fr = 0.0785 + 5.327 ≤ ξv̄ = 6.32 (✓), k2 = 100 gives 0.0785 + 12.68 (✗).
    t = tab  # the session's page on the default scenario, as it opened
    params = lambda: t.session.state.setup.robots[0].controller_params  # noqa: E731
    analysed(t)
    for name, value in (("k1", "0.001"), ("k2", "10")):
        box = t.number_box(name)
        box.fill(value)
        box.press("Enter")
        wait_for(lambda n=name, v=value: getattr(params(), n) == float(v), what=name)
        t.page.wait_for_timeout(300)
    analysed(t)
    statement = "Fa + Fr ≤ min(ξv̄, ā − ξv̄)"
    wait_for(lambda: condition_line(t, statement).startswith("✓"), timeout=60, what="✓")
    assert "5.406" in condition_line(t, statement)
    box = t.number_box("k2")
    box.fill("100")
    box.press("Enter")
    wait_for(lambda: params().k2 == 100.0, what="k2 = 100")
    analysed(t)
    wait_for(lambda: condition_line(t, statement).startswith("✗"), timeout=60, what="✗")
    assert "12.76" in condition_line(t, statement)
