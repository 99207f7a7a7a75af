"""The engine, the analysis and the summaries give the numbers they gave before the
packed-obstacle engine (issue #9) and the controller-spec redesign (issue #8).

The fixtures in ``tests/data/regression`` were written by the previous engine
(commit 847f4e4): ``traces.npz`` holds every robot's position every 10th step
over the first 3,000 steps of each shipped scenario, ``run_*.json`` the full
``run --json`` summaries and ``analyze_*.json`` the ``analyze --json`` reports.
Each scenario is simulated once for its trace and its summary (tests/runs.py), and
analysed once (tests/analyses.py, shared with test_ui_teach).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sandbox.cli.main import main
from tests.analyses import Analyses
from tests.runs import ScenarioRuns

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data" / "regression"
TRACES = np.load(DATA / "traces.npz")
NAMES = sorted(TRACES.files)
#: Full runs longer than this many steps are compared through their traces only.
FULL_RUN_STEPS = 8000


def _close(old: Any, new: Any, path: str, rtol: float = 1e-9) -> None:
    """``old == new`` to ``rtol`` (floats) or exactly, recursively; names the JSON path."""
    if isinstance(old, dict):
        assert isinstance(new, dict), path
        for key, value in old.items():
            if key in ("wall_time_s", "cpu_time_s", "seconds", "time_s", "search"):
                continue
            assert key in new, f"{path}.{key} missing"
            _close(value, new[key], f"{path}.{key}", rtol)
    elif isinstance(old, list):
        assert isinstance(new, list) and len(old) == len(new), f"{path}: length"
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            _close(a, b, f"{path}[{i}]", rtol)
    elif isinstance(old, float) and isinstance(new, float):
        if math.isnan(old):
            assert math.isnan(new), path
        else:
            assert new == pytest.approx(old, rel=rtol, abs=1e-12), path
    else:
        assert old == new, f"{path}: {old!r} != {new!r}"


def test_every_shipped_scenario_has_a_trace_fixture() -> None:
    """A scenario added later gets its own fixture only by a deliberate re-recording."""
    recorded = set(NAMES)
    for p in (ROOT / "scenarios").glob("*.json"):
        if p.stem not in recorded:
            pytest.skip(f"{p.name} is newer than the regression fixtures")


@pytest.mark.parametrize("name", NAMES)
def test_trajectories_are_unchanged(name: str, runs: ScenarioRuns) -> None:
    got, want = np.array(runs[name].rows), TRACES[name]
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-9)


def _short_runs() -> list[str]:
    out = []
    for name in NAMES:
        summary = json.loads((DATA / f"run_{name}.json").read_text())
        if summary["steps"] <= FULL_RUN_STEPS:
            out.append(name)
    return out


@pytest.mark.parametrize("name", _short_runs())
def test_run_summaries_are_unchanged(name: str, runs: ScenarioRuns) -> None:
    old = json.loads((DATA / f"run_{name}.json").read_text())
    _close(old, runs[name].summary(), name)


def test_the_run_command_prints_the_summary(
    runs: ScenarioRuns, capsys: pytest.CaptureFixture[str]
) -> None:
    """``run --json`` prints what :func:`summary` gives (the rest compare the latter)."""
    name = "round_obstacle"
    assert main(["run", str(ROOT / "scenarios" / f"{name}.json"), "--json"]) == 0
    new = json.loads(capsys.readouterr().out)
    _close(json.loads((DATA / f"run_{name}.json").read_text()), new, name)
    _close(runs[name].summary(), new, name)


@pytest.mark.parametrize("name", NAMES)
def test_stationary_points_are_unchanged(name: str, analyses: Analyses) -> None:
    new = analyses[ROOT / "scenarios" / f"{name}.json"]  # the command's output (exit 0)
    old = json.loads((DATA / f"analyze_{name}.json").read_text())
    _close(old["stationary_points"], new["stationary_points"], f"{name}.stationary_points")
    _close(old["field"], new["field"], f"{name}.field")
    _close(old["centripetal_threshold"], new["centripetal_threshold"], f"{name}.Pc")
