"""Fixtures shared by the test modules.

The browser fixtures (tests/browser_util.py) are session-scoped: one Chromium
process, one server on the default scenario and one page on it serve every browser
module.  So that an idle page does not load the machine while the headless tests
run, and the modules on the shared page follow one another, the browser modules run
last: headless modules first, then browser modules with their own servers, then
those on the shared default page (each group in collection order, whole modules).
"""

from __future__ import annotations

import pytest

from tests.analyses import Analyses
from tests.browser_util import app, browser, shared_tab, tab  # noqa: F401
from tests.runs import ScenarioRuns

#: Fixtures that put a module on the session's default server.
_SHARED = {"app", "shared_tab", "tab"}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Reorder whole modules (stable): headless, browser, browser on the shared page."""
    group: dict[str, int] = {}
    for item in items:
        path = str(item.path)
        rank = 0
        if item.get_closest_marker("browser") is not None:
            # A module's own ``app`` or ``tab`` fixture (test_ui_formation) is not shared.
            own = set(vars(item.module)) if item.module is not None else set()
            rank = 2 if (set(getattr(item, "fixturenames", ())) & _SHARED) - own else 1
        group[path] = max(group.get(path, 0), rank)
    items.sort(key=lambda item: group[str(item.path)])


@pytest.fixture(scope="session")
def runs() -> ScenarioRuns:
    """The shipped scenarios' runs, each simulated once per session (tests/runs.py)."""
    return ScenarioRuns()


@pytest.fixture(scope="session")
def analyses() -> Analyses:
    """``analyze --json`` of a scenario file, run once per session (tests/analyses.py)."""
    return Analyses()
