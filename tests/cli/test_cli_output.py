"""Output files (issue #15 item 5): checked before the work, written atomically."""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import stat
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sandbox.cli.main import main
from sandbox.sim.trace import atomic_output

ROOT = Path(__file__).resolve().parents[2]
ROUND = str(ROOT / "scenarios" / "round_obstacle.json")
OLD = b"t,robot,qx,qy\n0.000000,r1,2,3\n" * 100  # the previous trace, byte for byte


def cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


# -- checked before the work starts ----------------------------------------------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", ROUND, "--out", ""], "error: --out must name a file (.json, .csv, .npz)"),
        (["run", ROUND, "--out", "trace.txt"], "error: --out must end in one of .json, .csv, .npz"),
        (["basin", ROUND, "--out", ""], "error: --out must name a file (.png, .json)"),
        (["basin", ROUND, "--out", "map.jpg"], "error: --out must end in one of .png, .json"),
        (["basin", ROUND, "--out", "/nonexistent/map.png"], "error: cannot write /nonexistent/"),
    ],
)
def test_bad_out_is_refused_before_any_work(
    args: list[str], message: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sandbox.scenario as scenario
    import sandbox.sim.batch as batch

    def never(*a: Any, **k: Any) -> Any:
        raise AssertionError("work started before --out was checked")

    monkeypatch.setattr(batch, "basin_map", never)
    monkeypatch.setattr(scenario, "load_scenario", never)
    code, out, err = cli(*args)
    assert code == 2 and out == ""
    assert err.startswith(message), err


def test_a_read_only_destination_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "t.csv"
    target.write_bytes(OLD)
    target.chmod(0o444)
    if os.access(target, os.W_OK):  # root ignores permissions
        pytest.skip("running as root: every file is writable")
    code, _, err = cli("run", ROUND, "--duration", "0.1", "--out", str(target))
    assert code == 2 and "it exists and is not a writable file" in err
    assert target.read_bytes() == OLD


# -- written atomically ------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
def test_run_replaces_the_old_trace_whole(tmp_path: Path, suffix: str) -> None:
    target = tmp_path / f"t{suffix}"
    target.write_bytes(OLD)
    target.chmod(0o640)
    assert cli("run", ROUND, "--duration", "0.5", "--out", str(target), "--json")[0] == 0
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert leftovers(tmp_path) == []
    if suffix == ".csv":
        lines = target.read_text().splitlines()
        assert lines[0].startswith("t,robot,qx,qy,vx,vy") and len(lines) == 52
    elif suffix == ".json":
        doc = json.loads(target.read_text())
        assert doc["robots"] == ["r1"] and len(doc["steps"]) == 51
    else:
        assert np.load(target)["position"].shape == (51, 1, 2)


def test_a_failed_write_leaves_the_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sandbox.sim.trace as trace

    def full_disk(sim: Any, ids: list[str], fh: io.TextIOBase) -> None:
        fh.write("t,robot\n0.0,r1\n")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(trace, "_write_csv", full_disk)
    target = tmp_path / "t.csv"
    target.write_bytes(OLD)
    code, _, err = cli("run", ROUND, "--duration", "0.2", "--out", str(target))
    assert code == 2 and err == f"error: cannot write {target}: No space left on device\n"
    assert target.read_bytes() == OLD
    assert leftovers(tmp_path) == []


#: A child that writes half a file through ``atomic_output`` and waits to be killed.
HALF_WRITE = """
import sys, time
from pathlib import Path
from sandbox.sim.trace import atomic_output
with atomic_output(Path(sys.argv[1])) as fh:
    fh.write(b"new,half,written\\n" * 50_000)
    fh.flush()
    print("mid", flush=True)
    time.sleep(60)
"""

#: The real ``run --out`` whose CSV writer stops half-way until it is killed.
HALF_RUN = """
import sys, time
import sandbox.sim.trace as trace
original = trace._write_csv
def slow(sim, ids, fh):
    fh.write("t,robot\\n" * 10_000)
    fh.flush()
    print("mid", flush=True)
    time.sleep(60)
trace._write_csv = slow
from sandbox.cli.main import main
main(["run", sys.argv[2], "--duration", "0.5", "--out", sys.argv[1]])
"""


@pytest.mark.parametrize("script", [HALF_WRITE, HALF_RUN], ids=["atomic_output", "run --out"])
def test_sigkill_mid_write_leaves_the_old_file_byte_identical(tmp_path: Path, script: str) -> None:
    target = tmp_path / "trace.csv"
    target.write_bytes(OLD)
    child = subprocess.Popen(
        [sys.executable, "-c", script, str(target), ROUND],
        stdout=subprocess.PIPE,
        cwd=ROOT,
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == b"mid"  # the temporary file is half written
        (stale,) = leftovers(tmp_path)
        assert (tmp_path / stale).stat().st_size > 0
        child.send_signal(signal.SIGKILL)
        assert child.wait(timeout=30) == -signal.SIGKILL
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert target.read_bytes() == OLD
    assert leftovers(tmp_path) == [stale]  # a killed process cannot clean up; never the target


def test_atomic_output_removes_its_temporary_file_on_error(tmp_path: Path) -> None:
    target = tmp_path / "x.json"
    target.write_bytes(OLD)
    with pytest.raises(RuntimeError), atomic_output(target) as fh:
        fh.write(b"partial")
        raise RuntimeError("interrupted")
    assert target.read_bytes() == OLD and leftovers(tmp_path) == []


def test_basin_writes_png_and_json(tmp_path: Path) -> None:
    png, doc = tmp_path / "map.png", tmp_path / "map.json"
    png.write_bytes(OLD)
    for out in (png, doc):
        code, stdout, err = cli(
            "basin", ROUND, "--grid", "2", "--duration", "0.5", "--out", str(out)
        )
        assert code == 0, err
        assert stdout.startswith(f"{out}: pfm, 2×2 starts:")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sum(json.loads(doc.read_text())["counts"].values()) == 4
    assert leftovers(tmp_path) == []
