"""Unusable command-line flags exit 2 at once, naming the flag, without a traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def sandbox_command(*args: str) -> subprocess.CompletedProcess[str]:
    """``python -m sandbox ARGS`` from the repository root."""
    return subprocess.run(
        [sys.executable, "-m", "sandbox", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "scenarios/round_obstacle.json", "--duration", "inf"], "finite number > 0"),
        (["run", "scenarios/round_obstacle.json", "--duration", "1e12"], "more than 1e+07 steps"),
        (["run", "scenarios/round_obstacle.json", "--out", "/nonexistent/x.json"], "no directory"),
        (["run", "scenarios/round_obstacle.json", "--out", "tests/data"], "--out must end in"),
        (["serve", "--port", "99999"], "0..65535"),
        (["serve", "--host", "256.1.1.1"], "is not an address"),
    ],
)
def test_bad_flags_exit_2_at_once(args: list[str], message: str) -> None:
    res = sandbox_command(*args)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr and "Traceback" not in res.stderr


def test_out_directory_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "d.json"
    target.mkdir()
    res = sandbox_command("run", "scenarios/round_obstacle.json", "--out", str(target))
    assert res.returncode == 2 and "it is a directory" in res.stderr
