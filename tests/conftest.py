"""Fixtures shared by the test modules."""

import pytest

from tests.browser_util import shared_tab, tab  # noqa: F401
from tests.runs import ScenarioRuns


@pytest.fixture(scope="session")
def runs() -> ScenarioRuns:
    """The shipped scenarios' runs, each simulated once per session (tests/runs.py)."""
    return ScenarioRuns()
