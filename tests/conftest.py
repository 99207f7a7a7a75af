"""Fixtures shared by the test modules.

The browser fixtures (tests/browser_util.py) are session-scoped: one Chromium
process, one server on the default scenario and one page on it serve every browser
module.  So that an idle page does not load the machine while the headless tests
run, and the modules on the shared page follow one another, the browser modules run
last: headless modules first (those that read the long runs simulated in the
background, tests/background_runs.py, after the others), then browser modules with
their own servers, then those on the shared default page (each group in collection
order, whole modules).
"""

from __future__ import annotations

import pytest

from tests import background_runs
from tests.analyses import Analyses
from tests.browser_util import app, browser, shared_tab, tab  # noqa: F401
from tests.runs import ScenarioRuns

#: Fixtures that put a module on the session's default server.
_SHARED = {"app", "shared_tab", "tab"}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Reorder whole modules (stable): headless, the headless readers of the background
    runs (tests/background_runs.py), browser, browser on the shared page."""
    group: dict[str, float] = {}
    for item in items:
        path = str(item.path)
        rank = 0.5 if item.path.name in background_runs.READERS else 0.0
        if item.get_closest_marker("browser") is not None:
            # A module's own ``app`` or ``tab`` fixture (test_ui_formation) is not shared.
            own = set(vars(item.module)) if item.module is not None else set()
            rank = 2 if (set(getattr(item, "fixturenames", ())) & _SHARED) - own else 1
        group[path] = max(group.get(path, 0), rank)
    items.sort(key=lambda item: group[str(item.path)])


def pytest_collection_finish(session: pytest.Session) -> None:
    """Start simulating the long runs the collected tests read on the second core."""
    readers = [
        item
        for item in session.items
        if item.path.name in background_runs.READERS and "runs" in getattr(item, "fixturenames", ())
    ]
    if session.config.option.collectonly or not readers or not background_runs.enabled():
        return
    if background_runs.CURRENT is None:
        background_runs.CURRENT = background_runs.Background(background_runs.LONG)


def _stop_background() -> None:
    bg, background_runs.CURRENT = background_runs.CURRENT, None
    if bg is not None:
        bg.stop()


def pytest_runtest_setup(item: pytest.Item) -> None:
    """No background simulation beside Chromium (the headless readers came before)."""
    if background_runs.CURRENT is not None and item.get_closest_marker("browser") is not None:
        _stop_background()


def pytest_sessionfinish(session: pytest.Session) -> None:
    _stop_background()


@pytest.fixture(scope="session")
def runs() -> ScenarioRuns:
    """The shipped scenarios' runs, each simulated once per session (tests/runs.py)."""
    return ScenarioRuns()


@pytest.fixture(scope="session")
def analyses() -> Analyses:
    """``analyze --json`` of a scenario file, run once per session (tests/analyses.py)."""
    return Analyses()
