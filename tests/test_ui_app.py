"""``reactive-sandbox serve`` as a process: URL, port fallback, clean stop, bad input."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from tests.browser_util import free_port

ROOT = Path(__file__).resolve().parents[1]
URL = re.compile(r"http://127\.0\.0\.1:(\d+)")


def start(*args: str) -> tuple[subprocess.Popen[str], int]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandbox", "serve", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert proc.stdout is not None
    deadline = time.time() + 60
    while time.time() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        m = URL.search(line)
        if m:
            return proc, int(m.group(1))
    proc.kill()
    raise AssertionError(f"no URL printed; stderr: {proc.stderr.read() if proc.stderr else ''}")


def stop(proc: subprocess.Popen[str], sig: int) -> float:
    start_t = time.time()
    proc.send_signal(sig)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    return time.time() - start_t


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_serve_prints_url_serves_page_and_stops_on_signal(sig: int):
    port = free_port()
    proc, bound = start("--port", str(port))
    try:
        assert bound == port
        with urllib.request.urlopen(f"http://127.0.0.1:{bound}/", timeout=10) as r:
            assert r.status == 200
            assert "<html" in r.read().decode("utf-8", "replace").lower()
    finally:
        took = stop(proc, sig)
    assert proc.returncode == 0
    assert took < 6.0
    err = proc.stderr.read() if proc.stderr else ""
    assert "Traceback" not in err


def test_serve_moves_to_the_next_free_port():
    port = free_port()
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", port))
        blocker.listen()
        proc, bound = start("--port", str(port), "scenarios/round_obstacle.json")
        try:
            assert bound != port
            with urllib.request.urlopen(f"http://127.0.0.1:{bound}/", timeout=10) as r:
                assert r.status == 200
        finally:
            stop(proc, signal.SIGTERM)
    assert proc.returncode == 0


def test_serve_binds_loopback_by_default():
    port = free_port()
    proc, bound = start("--port", str(port))
    try:
        addrs = [a for a in _local_addresses() if not a.startswith("127.")]
        for addr in addrs[:1]:
            with socket.socket() as s, pytest.raises(OSError):
                s.settimeout(2)
                s.connect((addr, bound))
    finally:
        stop(proc, signal.SIGTERM)


def _local_addresses() -> list[str]:
    try:
        out = subprocess.run(["hostname", "-I"], capture_output=True, text=True, timeout=5)
        return out.stdout.split()
    except (OSError, subprocess.SubprocessError):
        return []


def test_serve_rejects_a_bad_scenario(tmp_path: Path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 7}')
    r = subprocess.run(
        [sys.executable, "-m", "sandbox", "serve", str(bad), "--port", str(free_port())],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert "bad.json" in r.stderr and "Traceback" not in r.stderr
