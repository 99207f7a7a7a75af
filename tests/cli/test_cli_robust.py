"""The command line never shows a traceback (issue #15 item 3, #9 item 5, #13 item 5).

Unusable numbers exit 2 naming the gain's JSON path; a run that goes non-finite
exits 1 naming the robot and the time; JSON output is always strict JSON; a
closed stdout ends quietly; ``run``, ``validate`` and ``list`` never import viser.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sandbox.cli.main import main
from sandbox.report.io import Progress, strict_dumps

ROOT = Path(__file__).resolve().parents[2]
ROUND_PATH = ROOT / "scenarios" / "round_obstacle.json"
ROUND: dict[str, Any] = json.loads(ROUND_PATH.read_text())


def write(path: Path, mutate: Any = None) -> Path:
    doc = copy.deepcopy(ROUND)
    if mutate is not None:
        mutate(doc)
    path.write_text(json.dumps(doc))
    return path


def gains(**values: float) -> Any:
    return lambda d: d["robots"][0]["controller"].update(values)


def strict_loads(text: str) -> Any:
    """``json.loads`` that refuses ``NaN`` and ``Infinity``."""

    def refuse(name: str) -> None:
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def cli(*args: str) -> tuple[int, str, str]:
    """``main(args)`` in-process: exit code, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


# -- start-up: lazy imports ------------------------------------------------------------

HEAVY = ("viser", "PIL", "sandbox.ui", "sandbox.core.analysis")


@pytest.mark.parametrize(
    "args",
    [
        ["validate", str(ROUND_PATH)],
        ["run", str(ROUND_PATH), "--duration", "0.05", "--json"],
        ["list", "--json"],
        ["schema"],
    ],
    ids=["validate", "run", "list", "schema"],
)
def test_light_commands_do_not_import_viser(args: list[str]) -> None:
    code = (
        "import contextlib, io, sys\n"
        "from sandbox.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    rc = main({args!r})\n"
        f"heavy = [m for m in sys.modules if m.split('.')[0] in {HEAVY!r} or m.startswith({HEAVY!r})]\n"
        "print(rc, heavy)\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "0 []", res.stdout


# -- closed pipes, strict JSON, catch-alls ----------------------------------------------


class ClosedPipe(io.StringIO):
    def write(self, s: str) -> int:
        raise BrokenPipeError(32, "Broken pipe")


def test_a_closed_stdout_ends_quietly() -> None:
    err = io.StringIO()
    with contextlib.redirect_stdout(ClosedPipe()), contextlib.redirect_stderr(err):
        assert main(["schema"]) == 0
    assert err.getvalue() == ""


def test_schema_into_a_pipe_closed_after_one_line() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandbox", "schema"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
    )
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.readline().strip() == b"{"
    proc.stdout.close()
    stderr = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 0
    assert "Traceback" not in stderr and "Exception ignored" not in stderr


def test_strict_dumps_maps_non_finite_to_null() -> None:
    doc = {"a": math.inf, "b": [1.0, -math.inf, math.nan], "c": {"d": 2}}
    assert strict_loads(strict_dumps(doc)) == {"a": None, "b": [1.0, None, None], "c": {"d": 2}}


def test_a_bug_is_one_line_and_exit_1(monkeypatch: pytest.MonkeyPatch) -> None:
    import sandbox.cli.main as cli_module

    def boom(args: object) -> int:
        raise RuntimeError("unexpected")

    monkeypatch.setattr(cli_module, "cmd_list", boom)
    code, _, err = cli("list")
    assert code == 1
    assert err.startswith("error: internal error in list: RuntimeError: unexpected (")
    assert "Traceback" not in err


# -- runs that go non-finite -------------------------------------------------------------


def test_a_run_whose_figures_go_non_finite_exits_1(monkeypatch: pytest.MonkeyPatch) -> None:
    import sandbox.sim.trace as trace

    original = trace.summary

    def inf_summary(*args: Any, **kwargs: Any) -> dict[str, Any]:
        doc = original(*args, **kwargs)
        doc["robots"][0]["final_distance"] = math.inf
        return doc

    monkeypatch.setattr(trace, "summary", inf_summary)
    code, out, err = cli("run", str(ROUND_PATH), "--duration", "0.1", "--json")
    assert code == 1 and out == ""
    assert (
        err
        == "error: the run went non-finite by t = 0.100 s: robot 'r1': final_distance became inf\n"
    )


def test_a_failure_inside_a_controller_exits_1_with_time(monkeypatch: pytest.MonkeyPatch) -> None:
    from sandbox.sim.engine import Simulation

    original = Simulation.step

    def step(self: Simulation) -> None:
        if self.steps == 3:
            raise ZeroDivisionError("float division by zero")
        original(self)

    monkeypatch.setattr(Simulation, "step", step)
    code, _, err = cli("run", str(ROUND_PATH), "--duration", "1", "--json")
    assert code == 1
    assert err.startswith(
        "error: the run failed at t = 0.030 s (robots r1): ZeroDivisionError: float division by zero ("
    )


# -- analysis numbers ----------------------------------------------------------------------


def test_d_1e_minus_200_is_refused_naming_the_gain(tmp_path: Path) -> None:
    path = write(tmp_path / "tiny_d.json", gains(D=1e-200))
    message = (
        "error: robots[0].controller.D: k1 = 1, k2 = 100, D = 1e-200 cannot be analysed: "
        "D² = 0 is outside 1e-300..1e+300\n"
    )
    assert cli("analyze", str(path), "--json") == (2, "", message)
    out = tmp_path / "b.json"
    assert cli("basin", str(path), "--grid", "2", "--out", str(out)) == (2, "", message)
    assert not out.exists()


def test_tiny_gains_exit_2_naming_the_gains(tmp_path: Path) -> None:
    """k1 = k2 = 1e-12: below the search's absolute tolerance every seed looks stationary."""
    path = write(tmp_path / "tiny.json", gains(k1=1e-12, k2=1e-12))
    message = (
        "error: robots[0].controller.k1, robots[0].controller.k2: k1 = 1e-12, k2 = 1e-12, "
        "D = 1.5 cannot be analysed: the forces (2k1·L = 5.12e-11, k2/D = 6.67e-13) are below "
        "1000× the search's tolerance 1e-09: every point would look stationary\n"
    )
    assert cli("analyze", str(path), "--json") == (2, "", message)
    out = tmp_path / "b.png"
    assert cli("basin", str(path), "--grid", "2", "--out", str(out)) == (2, "", message)


def test_weak_repulsion_gives_conditions_not_a_crash(tmp_path: Path) -> None:
    """k2 = 1e-3 once divided by zero in Lemma 2.3.1's barrier inverse; now it holds."""
    path = write(tmp_path / "weak.json", gains(k2=1e-3))
    code, out, err = cli("analyze", str(path), "--json")
    assert code == 0 and "Traceback" not in err
    doc = strict_loads(out)
    assert doc["conditions"] and doc.get("conditions_error") is None
    lemma = next(c for c in doc["conditions"] if c["id"] == "lemma-2.3.1-2")
    assert lemma["holds"] is False and "Fr = ∞" in lemma["detail"]


def test_when_only_conditions_fail_the_points_are_still_reported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A condition that raises leaves the stationary points reported, with a warning."""
    import sandbox.report.analysis as cli_analysis

    def broken(inputs: object) -> list[object]:
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(cli_analysis, "check_conditions", broken)
    path = write(tmp_path / "weak.json", gains(k2=1e-3))
    code, out, err = cli("analyze", str(path), "--json")
    assert code == 0
    doc = strict_loads(out)
    assert doc["conditions"] == [] and doc["stationary_points"] == []
    assert doc["conditions_error"].startswith(
        "the theorem conditions could not be evaluated: ZeroDivisionError: float division by zero"
    )
    assert err.startswith(
        "warning: robots[0].controller.k1, robots[0].controller.k2, robots[0].controller.D: "
        "the theorem conditions could not be evaluated: ZeroDivisionError"
    )
    assert "Traceback" not in err and len(err.splitlines()) == 1
    code, out, _ = cli("analyze", str(path))
    assert code == 0 and "  none: the theorem conditions could not be evaluated" in out


def test_a_failing_stationary_search_exits_2_naming_the_gains(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import sandbox.report.analysis as analysis

    def broken(field: object, **_: object) -> None:
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(analysis, "find_stationary_points", broken)
    code, out, err = cli("analyze", str(ROUND_PATH))
    assert code == 2 and out == ""
    assert err.startswith(
        "error: robots[0].controller.k1, robots[0].controller.k2, robots[0].controller.D: "
        "the analysis failed for k1 = 1, k2 = 100, D = 1.5: ZeroDivisionError: float division "
        "by zero (test_cli_robust.py:"
    )


def test_an_analysis_out_of_memory_exits_2(monkeypatch: pytest.MonkeyPatch) -> None:
    import sandbox.report.analysis as analysis

    def hungry(field: object, **_: object) -> None:
        raise MemoryError("Unable to allocate 298. GiB")

    monkeypatch.setattr(analysis, "find_stationary_points", hungry)
    code, _, err = cli("analyze", str(ROUND_PATH), "--json")
    assert code == 2
    assert err.startswith(
        "error: obstacles: the analysis over 1 obstacles needs more memory than is available "
        "(MemoryError: Unable to allocate 298. GiB ("
    )


# -- progress --------------------------------------------------------------------------------


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_shows_an_estimate_on_a_terminal_only() -> None:
    tty = Terminal()
    bar = Progress("run x", stream=tty, interval=0.0)
    assert bar.line(0.25, 30.0) == (
        "run x [#######.......................]  25%  30 s, about 1 min 30 s left"
    )
    bar(0.5)
    bar(1.0)
    assert "run x [" in tty.getvalue() and tty.getvalue().endswith("\n")
    pipe = io.StringIO()
    quiet = Progress("run x", stream=pipe, interval=0.0)
    quiet(0.5)
    quiet.close()
    assert pipe.getvalue() == ""
    off = Terminal()
    Progress("run x", stream=off, enabled=False)(0.5)  # --json
    assert off.getvalue() == ""


# -- extreme but valid scenarios ----------------------------------------------------------------


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)


@st.composite
def extreme_scenarios(draw: st.DrawFn) -> dict[str, Any]:
    """Valid scenarios at the edges of every allowed range (round_obstacle, rescaled)."""
    s = draw(st.sampled_from([1e-4, 1e-2, 1.0, 1e3, 4e4]))
    kind = draw(st.sampled_from(["pfm", "switching"]))
    max_speed = draw(log_uniform(1e-300, 1e300))
    speed = draw(st.floats(0.0, 1.0)) * min(max_speed, 1e6)
    angle = draw(st.floats(0.0, 2 * math.pi))
    dt = draw(log_uniform(1e-6, 1.0))
    steps = draw(st.integers(1, 150))
    controller = {
        "kind": kind,
        "k1": draw(log_uniform(1e-300, 100.0)),
        "k2": draw(log_uniform(1e-300, 1e4)),
        "D": draw(log_uniform(1e-300, 1e4)),
        "xi": draw(log_uniform(1e-300, 100.0)),
    }
    if kind == "switching":
        controller["gamma"] = controller["xi"] / 2  # (2.3.3) needs ξ > γ
    return {
        "version": 1,
        "name": "extreme",
        "dimension": 2,
        "bounds": {"min": [0.0, 0.0], "max": [20.0 * s, 16.0 * s]},
        "obstacles": [
            {"id": "c1", "shape": "circle", "center": [10 * s, 8.5 * s], "radius": 2.5 * s}
        ],
        "targets": [{"id": "goal", "position": [18 * s, 13.5 * s]}],
        "robots": [
            {
                "id": "r1",
                "model": {
                    "kind": "double_integrator",
                    "radius": 0.5 * s * draw(st.floats(0.0, 1.0)),
                    "sensor_range": draw(log_uniform(1e-6, 1e6)),
                    "max_speed": max_speed,
                },
                "start": {
                    "position": [2 * s, 3 * s],
                    "velocity": [speed * math.cos(angle), speed * math.sin(angle)],
                },
                "target": "goal",
                "controller": controller,
            }
        ],
        "sim": {"dt": dt, "duration": dt * steps, "goal_tolerance": 0.1 * s},
    }


def assert_clean(code: int, out: str, err: str, json_out: bool) -> None:
    assert code in (0, 1, 2), (code, err)
    assert "Traceback" not in err and "internal error" not in err, err
    if code == 0 and json_out:
        strict_loads(out)
    lines = err.strip().splitlines()
    if code == 0:
        assert all(line.startswith("warning: ") for line in lines), err
    else:
        assert len(lines) == 1 and lines[0].startswith("error: "), err


@settings(
    max_examples=20,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(extreme_scenarios())
def test_extreme_valid_scenarios_run_analyze_and_basin_cleanly(doc: dict[str, Any]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "extreme.json"
        path.write_text(json.dumps(doc))
        code, _, err = cli("validate", str(path))
        assert code == 0, err
        assert_clean(*cli("run", str(path), "--json"), json_out=True)
        assert_clean(*cli("analyze", str(path), "--json"), json_out=True)
        out = Path(tmp) / "basin.json"
        code, _, err = cli("basin", str(path), "--grid", "3", "--out", str(out))
        assert_clean(code, "", err, json_out=False)
        if code == 0:
            basin = strict_loads(out.read_text())
            assert sum(basin["counts"].values()) == 9
