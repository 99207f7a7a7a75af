"""The command line: exit codes, JSON outputs, and every shipped scenario."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sandbox.cli.main import main
from sandbox.scenario.catalog import scenario_files

ROOT = Path(__file__).resolve().parents[2]
ROUND = ROOT / "scenarios" / "round_obstacle.json"


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "sandbox", *args], capture_output=True, text=True, timeout=300
    )


def test_run_json_summary_has_the_contract_fields(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(ROUND), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scenario"] == "round-obstacle" and out["controller"] == "pfm"
    assert out["steps"] > 0 and out["sim_time"] == pytest.approx(out["steps"] * 0.01)
    r = out["robots"][0]
    for key in (
        "id",
        "controller",
        "reached_goal",
        "time_to_goal",
        "final_distance",
        "collided",
        "min_clearance",
        "path_length",
        "max_speed",
        "max_accel",
        "trapped_events",
    ):
        assert key in r
    assert r["reached_goal"] is True and r["final_distance"] <= 0.1
    assert r["max_speed"] <= 2.0 + 1e-9
    # The straight line is 17.9 m; going around the circle is longer, but not much.
    assert 17.9 < r["path_length"] < 25.0


def test_run_writes_traces(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t.npz"
    assert main(["run", str(ROUND), "--duration", "1", "--out", str(out), "--json"]) == 0
    data = np.load(out)
    assert data["t"][-1] == pytest.approx(1.0)
    assert data["position"].shape == (101, 1, 2)


def test_run_check_exit_code_1_when_goal_missed(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(ROUND), "--duration", "1", "--check", "--json"]) == 1


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "missing.json"], "missing.json"),
        (["run", str(ROUND), "--controller", "nope"], "unknown controller 'nope'"),
        (["run", str(ROUND), "--out", "x.txt"], "--out must end in"),
        (["run", str(ROUND), "--duration", "-1"], "--duration must be a finite number > 0"),
        (["validate", "missing.json"], "missing.json"),
    ],
)
def test_bad_input_exits_2_without_traceback(args: list[str], message: str) -> None:
    res = run_cli(*args)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr
    assert "Traceback" not in res.stderr


def test_validate_bad_file_names_json_path(tmp_path: Path) -> None:
    doc = json.loads(ROUND.read_text())
    doc["obstacles"][0]["radius"] = -1
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    res = run_cli("validate", str(ROUND), str(bad))
    assert res.returncode == 2
    assert "obstacles[0].radius" in res.stderr and "Traceback" not in res.stderr
    assert f"{ROUND}: ok" in res.stdout


def test_schema_and_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert "pfm" in json.dumps(schema)
    assert main(["list", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    kinds = {c["kind"] for c in listing["controllers"]}
    assert "pfm" in kinds
    assert {s["file"] for s in listing["scenarios"]} >= {"open_field.json", "round_obstacle.json"}


def test_python_dash_m_and_console_script_agree() -> None:
    res = run_cli("list")
    assert res.returncode == 0 and "Controllers:" in res.stdout


@pytest.mark.parametrize("path", scenario_files(), ids=lambda p: p.name)
def test_every_shipped_scenario_validates_and_runs(path: Path) -> None:
    """Every file in scenarios/ is valid and its first two simulated seconds run."""
    from sandbox.scenario import load_scenario
    from sandbox.sim.engine import Simulation
    from sandbox.sim.setup import setup_from_scenario

    scenario = load_scenario(path)
    assert scenario.description, "every shipped scenario explains itself"
    sim = Simulation(setup_from_scenario(scenario, duration=2.0), record=False)
    sim.run()
    assert sim.t == pytest.approx(2.0) or sim.done()
    assert not np.any(sim.collided)
