"""``import sandbox``: the lazy facade, the README's script as written, ``serve``'s handle."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

import sandbox

ROOT = Path(__file__).resolve().parents[2]


def _modules_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"{code}\nimport sys, json; print(json.dumps(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    ).stdout
    return set(json.loads(out.splitlines()[-1]))


def test_import_sandbox_exposes_the_api_lazily() -> None:
    loaded = _modules_after("import sandbox; names = sandbox.__all__")
    assert "sandbox" in loaded
    assert not {m for m in loaded if m.startswith(("sandbox.sim", "sandbox.ui", "viser"))}
    for name in ("load_scenario", "simulate", "analyze", "basin", "serve"):
        assert callable(getattr(sandbox, name)), name
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = sandbox.nope  # type: ignore[attr-defined]


def test_core_geometry_imports_neither_the_simulation_nor_viser() -> None:
    loaded = _modules_after("import sandbox.core.geometry")
    heavy = {m for m in loaded if m.startswith(("sandbox.sim", "sandbox.ui", "viser"))}
    assert heavy == set()


def readme_script() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python API", 1)[1]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match, "the README's Python API section has no python block"
    return match.group(1)


def test_the_readme_script_runs_as_written() -> None:
    done = subprocess.run(
        [sys.executable, "-c", readme_script()],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "r1 reached the goal: True"
    kinds = [line.split()[0] for line in lines[1:-1]]
    expected = sandbox.analyze("ch2_escape_2d")["stationary_points"]
    assert kinds == [p["kind"] for p in expected] and "local_minimum" in kinds
    counts = eval(lines[-1])  # the printed dict of outcome counts
    assert sum(counts.values()) == 64 and counts["reached"] > 0


def test_simulate_and_load_accept_a_document() -> None:
    doc = json.loads((ROOT / "scenarios" / "round_obstacle.json").read_text())
    doc["sim"]["duration"] = 5.0
    scenario = sandbox.load_scenario(doc)
    run = sandbox.simulate(scenario, record=False)
    assert run.summary["sim_time"] == pytest.approx(5.0)
    assert run.simulation.t == pytest.approx(5.0)


def test_serve_returns_a_handle_that_shows_the_scene_and_stops() -> None:
    handle = sandbox.serve("round_obstacle")
    try:
        assert handle.url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(handle.url, timeout=30) as page:
            assert page.status == 200
        frame = handle._repr_html_()
        assert f'src="{handle.url}"' in frame and "<iframe" in frame
    finally:
        handle.stop()
    assert not handle.running and "stopped" in handle._repr_html_()
    handle.stop()  # again: no error
