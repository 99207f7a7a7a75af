"""An install that works outside the checkout (issue #13, item 5).

The built-in scenarios are package data, named without a path from any folder;
``list`` says what ``run`` accepts; closed pipes end quietly; the built wheel,
installed into a fresh virtual environment outside the checkout, lists, runs and
serves from another folder.
"""

from __future__ import annotations

import json
import os
import pty
import shutil
import signal
import subprocess
import sys
import sysconfig
import time
import urllib.request
import zipfile
from pathlib import Path

import pytest

from sandbox.cli.main import main
from sandbox.scenario.catalog import builtin_dir, builtin_path, resolve_scenario, scenario_files
from tests.browser_util import free_port

ROOT = Path(__file__).resolve().parents[2]


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "REACTIVE_SANDBOX_SCENARIOS"}
    env.update(PYTHONPATH=str(ROOT), REACTIVE_SANDBOX_NUMBA="0", **extra)
    return env


def test_builtin_scenarios_are_package_data_and_the_repository_folder_too() -> None:
    package = ROOT / "sandbox" / "scenarios"
    assert builtin_dir() == package
    shipped = sorted(p.name for p in package.glob("*.json"))
    assert shipped == sorted(p.name for p in (ROOT / "scenarios").glob("*.json"))
    assert "ch2_escape_2d.json" in shipped and len(shipped) >= 19
    # One set of files: the package folder is the repository's scenarios/ folder.
    assert package.resolve() == (ROOT / "scenarios").resolve()


def test_a_builtin_is_named_without_a_path_from_any_folder(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("REACTIVE_SANDBOX_SCENARIOS", raising=False)
    escape = builtin_dir() / "ch2_escape_2d.json"
    assert resolve_scenario("ch2_escape_2d") == escape
    assert resolve_scenario("ch2_escape_2d.json") == escape
    assert resolve_scenario("nope") == Path("nope")
    assert builtin_path("../scenarios/ch2_escape_2d.json") is None  # a path is never a name
    # A file of that name in the current folder wins.
    (tmp_path / "ch2_escape_2d.json").write_text("{}")
    assert resolve_scenario("ch2_escape_2d.json") == Path("ch2_escape_2d.json")
    assert resolve_scenario("ch2_escape_2d") == escape
    # The override folder is searched first, and is what ``list`` shows.
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "round_obstacle.json").write_text("{}")
    monkeypatch.setenv("REACTIVE_SANDBOX_SCENARIOS", str(mine))
    assert resolve_scenario("round_obstacle") == mine / "round_obstacle.json"
    assert resolve_scenario("open_field") == builtin_dir() / "open_field.json"
    assert scenario_files() == [mine / "round_obstacle.json"]


def test_validate_and_run_by_name_from_another_folder(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("REACTIVE_SANDBOX_SCENARIOS", raising=False)
    assert main(["validate", "ch2_escape_2d.json", "round_obstacle"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines() == ["ch2_escape_2d.json: ok", "round_obstacle: ok"]
    assert main(["run", "round_obstacle", "--duration", "0.2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["scenario"] == "round-obstacle" and result["steps"] == 20
    assert main(["validate", "no_such_scenario"]) == 2
    err = capsys.readouterr().err
    assert "no_such_scenario: file not found" in err and "reactive-sandbox list" in err
    assert main(["serve", "no_such_scenario"]) == 2
    assert "reactive-sandbox list" in capsys.readouterr().err


def test_list_prints_name_title_and_what_run_accepts(capsys, monkeypatch) -> None:
    monkeypatch.delenv("REACTIVE_SANDBOX_SCENARIOS", raising=False)
    assert main(["list", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    by_file = {s["file"]: s for s in listing["scenarios"]}
    escape = by_file["ch2_escape_2d.json"]
    assert escape["run"] == "ch2_escape_2d" and escape["name"] == "ch2-escape-2d"
    assert escape["title"].startswith("Escaping local minima")
    assert Path(escape["path"]) == builtin_dir() / "ch2_escape_2d.json"
    assert all(resolve_scenario(s["run"]) == Path(s["path"]) for s in listing["scenarios"])
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    row = next(line for line in lines if line.strip().startswith("ch2_escape_2d "))
    assert "Escaping local minima" in row and "[ch2-escape-2d]" in row


@pytest.mark.parametrize(
    "argv",
    [
        ["schema"],
        ["list"],
        ["run", "round_obstacle", "--duration", "0.5", "--json"],
    ],
    ids=["schema", "list", "run-json"],
)
def test_a_closed_pipe_ends_quietly(argv: list[str], tmp_path: Path) -> None:
    """``reactive-sandbox schema | head -1`` and friends: exit 0, no traceback."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandbox", *argv],
        cwd=tmp_path,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    first = proc.stdout.read(10)  # ``head -c 10``
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 0, err
    assert len(first) == 10
    assert "Traceback" not in err and "BrokenPipe" not in err


def _with_tty_stderr(argv: list[str], cwd: Path) -> tuple[int, str, str]:
    """Run the CLI with stderr on a pseudo-terminal; (exit code, stdout, terminal text)."""
    leader, follower = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandbox", *argv],
        cwd=cwd,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=follower,
    )
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(leader)
    out = proc.stdout.read().decode() if proc.stdout else ""
    return proc.wait(timeout=60), out, b"".join(chunks).decode(errors="replace")


def test_run_draws_a_progress_bar_on_a_terminal_only(tmp_path: Path) -> None:
    code, out, tty = _with_tty_stderr(["run", "round_obstacle", "--duration", "2"], tmp_path)
    assert code == 0, tty
    assert "run round-obstacle [" in tty and "100%" in tty
    assert "[" not in out  # the bar never goes to stdout
    code, out, tty = _with_tty_stderr(
        ["run", "round_obstacle", "--duration", "2", "--json"], tmp_path
    )
    assert code == 0 and json.loads(out)["steps"] == 200
    assert "%" not in tty  # --json: no bar


# ------------------------------------------------------------------------ the wheel


def _site_packages(venv: Path) -> Path:
    found = sorted(venv.glob("lib/python3*/site-packages")) or sorted(
        venv.glob("Lib/site-packages")
    )
    assert found, f"no site-packages in {venv}"
    return found[0]


def _check(cmd: list[str], cwd: Path, env: dict[str, str]) -> str:
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"{cmd}: {done.stderr}"
    return done.stdout


@pytest.mark.slow
def test_the_wheel_installs_into_a_fresh_venv_and_works_from_another_folder(
    tmp_path: Path,
) -> None:
    """``pip wheel`` the project, install it outside the checkout, list, run and serve."""
    pytest.importorskip("setuptools", reason="the test extra installs setuptools")
    pytest.importorskip("wheel", reason="the test extra installs wheel")
    # Build from a copy: the checkout stays clean (no build/ or egg-info).
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    skip = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
    shutil.copytree(ROOT / "sandbox", src / "sandbox", symlinks=True, ignore=skip)
    shutil.copytree(ROOT / "scenarios", src / "scenarios", ignore=skip)
    shutil.copytree(ROOT / "benchmarks", src / "benchmarks", ignore=skip)  # as in a checkout
    dist = tmp_path / "dist"
    build_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    _check(
        [
            *pip,
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-w",
            str(dist),
            str(src),
        ],
        tmp_path,
        build_env,
    )
    (wheel,) = dist.glob("reactive_sandbox-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
    tools = {"loadtest.py", "loadtabs.py", "memtrace.py", "browser.py"}
    shipped_tools = [
        n for n in names if n.startswith(("benchmarks/", "tests/")) or n.split("/")[-1] in tools
    ]
    assert shipped_tools == [], "development tools inside the wheel"
    assert "sandbox/ui/malloc.py" in names and "sandbox/cli/bench.py" in names

    # A fresh venv that sees this interpreter's packages (viser, numpy, …) but not
    # the checkout: a .pth line adds them *after* its own site-packages, and .pth
    # files in them (the editable install's finder) are not run.
    venv = tmp_path / "venv"
    _check([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp_path, build_env)
    site = _site_packages(venv)
    outer = [p for p in sys.path if p.endswith("site-packages") and Path(p).is_dir()]
    outer.append(sysconfig.get_paths()["purelib"])
    (site / "outer.pth").write_text("\n".join(dict.fromkeys(outer)) + "\n")
    python = venv / "bin" / "python"
    _check(
        [
            str(python),
            "-m",
            "pip",
            "-q",
            "install",
            "--no-deps",
            "--no-index",
            "--ignore-installed",
            str(wheel),
        ],
        tmp_path,
        build_env,
    )

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "REACTIVE_SANDBOX_SCENARIOS", "VIRTUAL_ENV")
    }
    env["REACTIVE_SANDBOX_NUMBA"] = "0"  # no first-time compilation in this test
    where = _check([str(python), "-c", "import sandbox; print(sandbox.__file__)"], elsewhere, env)
    assert Path(where.strip()).is_relative_to(site), where
    script = str(venv / "bin" / "reactive-sandbox")

    listing = json.loads(_check([script, "list", "--json"], elsewhere, env))
    runs = {s["run"]: Path(s["path"]) for s in listing["scenarios"]}
    assert len(runs) >= 19 and "ch2_escape_2d" in runs
    assert all(p.is_relative_to(site / "sandbox" / "scenarios") for p in runs.values())
    assert not any(p.is_symlink() for p in (site / "sandbox").iterdir())

    result = json.loads(
        _check([script, "run", "ch2_escape_2d", "--json", "--duration", "0.5"], elsewhere, env)
    )
    assert result["scenario"] == "ch2-escape-2d" and result["steps"] == 50
    assert [r["id"] for r in result["robots"]] == ["r1", "r2", "r3"]

    port = free_port()
    proc = subprocess.Popen(
        [script, "serve", "ch2_escape_2d", "--port", str(port)],
        cwd=elsewhere,
        env={**env, "PYTHONUNBUFFERED": "1"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert f"http://127.0.0.1:{port}" in line, line
        page = ""
        deadline = time.monotonic() + 30  # a guard against a hang, not a measurement
        while time.monotonic() < deadline and "<html" not in page.lower():
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as r:
                    page = r.read().decode("utf-8", "replace")
            except OSError:
                time.sleep(0.2)
        assert "<html" in page.lower()
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    err = proc.stderr.read() if proc.stderr else ""
    assert proc.returncode == 0, err
    assert "Traceback" not in err
