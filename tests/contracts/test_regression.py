"""The engine, the analysis and the summaries give the numbers they gave before the
packed-obstacle engine (issue #9) and the controller-spec redesign (issue #8).

The fixtures in ``tests/data/regression`` hold, for every shipped scenario
(``scenarios/*.json``): the trace, every robot's position every 10th step over the
first 3,000 steps; ``run_<name>.json``, the full ``run --json`` summary; and
``analyze_<name>.json``, the ``analyze --json`` report.  Those of the Ch. 2, 4 and 5
scenarios, ``open_field`` and ``round_obstacle`` were written by the previous engine
(commit 847f4e4), their traces in one archive, ``traces.npz``; the scenarios added
since (Ch. 3 and Ch. 6) were recorded later by :data:`RECORD`, each trace in its own
``trace_<name>.npy``.  Each scenario is simulated once for its trace and its summary
(tests/runs.py), and analysed once (tests/analyses.py, shared with test_ui_teach).

A shipped scenario without a fixture fails, naming the file.  ``REGRESSION_RECORD=1``
writes the missing ones from this run (never overwriting a file: re-recording one is
deleting it first), and the tests that wrote them still fail, naming what they wrote,
so that a recording run is never taken for a passing one.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import pytest

from sandbox.cli.main import main
from sandbox.report.io import strict_dumps
from tests.analyses import Analyses
from tests.runs import ScenarioRuns

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parents[1] / "data" / "regression"
#: The previous engine's traces, one array per scenario it knew.
TRACES = np.load(DATA / "traces.npz")
#: Every shipped scenario: each must have its fixtures.
NAMES = sorted(p.stem for p in (ROOT / "scenarios").glob("*.json"))
#: Full runs longer than this many steps are compared through their traces only.
FULL_RUN_STEPS = 8000
#: ``REGRESSION_RECORD=1``: write the missing fixtures from this run (see the docstring).
RECORD = os.environ.get("REGRESSION_RECORD") == "1"


def trace_file(name: str) -> Path:
    """Where the trace of a scenario recorded after ``traces.npz`` is kept."""
    return DATA / f"trace_{name}.npy"


def fixture_files(name: str) -> dict[str, Path]:
    """The fixture files of scenario ``name``: trace, run summary and analysis."""
    return {
        "trace": DATA / "traces.npz" if name in TRACES.files else trace_file(name),
        "run": DATA / f"run_{name}.json",
        "analyze": DATA / f"analyze_{name}.json",
    }


def missing_fixtures(name: str) -> list[str]:
    """The fixture files scenario ``name`` lacks, relative to the repository."""
    return [
        str(path.relative_to(ROOT)) for path in fixture_files(name).values() if not path.is_file()
    ]


def _missing(path: Path, write: Callable[[Path], object]) -> NoReturn:
    """Fail for the missing fixture ``path``; with :data:`RECORD`, write it first."""
    rel = path.relative_to(ROOT)
    if not RECORD:
        pytest.fail(f"{rel} is missing (REGRESSION_RECORD=1 records it from this run)")
    assert not path.exists(), path  # never overwritten
    write(path)
    pytest.fail(f"recorded {rel} (REGRESSION_RECORD=1): check it, commit it, run again")


def _json_fixture(path: Path, new: Callable[[], dict[str, Any]]) -> Any:
    """The JSON document at ``path`` (recorded as the command prints ``new()``)."""
    if not path.is_file():
        _missing(path, lambda p: p.write_text(strict_dumps(new()) + "\n"))
    return json.loads(path.read_text())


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


def test_every_shipped_scenario_has_its_fixtures() -> None:
    """A scenario added later gets its fixtures only by a deliberate recording."""
    assert len(NAMES) >= 19  # the scenarios directory was found
    missing = [f for name in NAMES for f in missing_fixtures(name)]
    assert not missing, f"missing regression fixtures: {', '.join(missing)}"


def test_every_trace_fixture_is_of_a_shipped_scenario() -> None:
    """A trace is kept in one place: ``traces.npz`` or its own file, not both."""
    separate = sorted(p.stem.removeprefix("trace_") for p in DATA.glob("trace_*.npy"))
    assert set(TRACES.files) <= set(NAMES)
    assert set(separate) <= set(NAMES) and not set(separate) & set(TRACES.files)


@pytest.mark.parametrize("name", NAMES)
def test_trajectories_are_unchanged(name: str, runs: ScenarioRuns) -> None:
    got = np.array(runs[name].rows)
    if name in TRACES.files:
        want = TRACES[name]
    elif trace_file(name).is_file():
        want = np.load(trace_file(name), allow_pickle=False)
    else:
        _missing(trace_file(name), lambda p: np.save(p, got, allow_pickle=False))
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-9)


def _short_runs() -> list[str]:
    """The scenarios whose whole run is compared (and those not recorded yet)."""
    out = []
    for name in NAMES:
        path = DATA / f"run_{name}.json"
        if not path.is_file() or json.loads(path.read_text())["steps"] <= FULL_RUN_STEPS:
            out.append(name)
    return out


@pytest.mark.parametrize("name", _short_runs())
def test_run_summaries_are_unchanged(name: str, runs: ScenarioRuns) -> None:
    old = _json_fixture(DATA / f"run_{name}.json", runs[name].summary)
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
    old = _json_fixture(DATA / f"analyze_{name}.json", lambda: new)
    _close(old["stationary_points"], new["stationary_points"], f"{name}.stationary_points")
    _close(old["field"], new["field"], f"{name}.field")
    _close(old["centripetal_threshold"], new["centripetal_threshold"], f"{name}.Pc")
