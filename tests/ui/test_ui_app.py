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

ROOT = Path(__file__).resolve().parents[2]
URL = re.compile(r"http://127\.0\.0\.1:(\d+)")


def start(*args: str) -> tuple[subprocess.Popen[str], int, list[str]]:
    """The ``serve`` process, the port of the URL it printed, and its stdout up to it."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandbox", "serve", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert proc.stdout is not None
    printed: list[str] = []
    deadline = time.time() + 60
    while time.time() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        printed.append(line)
        m = URL.search(line)
        if m:
            return proc, int(m.group(1)), printed
    proc.kill()
    raise AssertionError(f"no URL printed; stderr: {proc.stderr.read() if proc.stderr else ''}")


def stop(proc: subprocess.Popen[str], sig: int) -> None:
    """Send ``sig`` and wait for the exit (killed, and an error, if it does not come)."""
    proc.send_signal(sig)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_serve_prints_url_serves_page_and_stops_on_signal(sig: int):
    port = free_port()
    proc, bound, _ = start("--port", str(port))
    try:
        assert bound == port
        with urllib.request.urlopen(f"http://127.0.0.1:{bound}/", timeout=10) as r:
            assert r.status == 200
            assert "<html" in r.read().decode("utf-8", "replace").lower()
    finally:
        stop(proc, sig)
    # 0, not -sig: the handler ran and serve() returned through its clean-stop path.
    assert proc.returncode == 0
    err = proc.stderr.read() if proc.stderr else ""
    assert "stopping…" in err and "Traceback" not in err


def test_serve_moves_to_the_next_free_port():
    port = free_port()
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", port))
        blocker.listen()
        proc, bound, _ = start("--port", str(port), "scenarios/round_obstacle.json")
        try:
            assert bound != port
            with urllib.request.urlopen(f"http://127.0.0.1:{bound}/", timeout=10) as r:
                assert r.status == 200
        finally:
            stop(proc, signal.SIGTERM)
    assert proc.returncode == 0


def test_serve_binds_loopback_by_default() -> None:
    """Without ``--host`` the server listens on 127.0.0.1 only: it prints that URL and no
    network warning, answers there, and refuses this machine's other IPv4 addresses.

    127.0.0.2 is one of them on Linux (the whole of 127/8 is on ``lo``), so the refusal
    is checked on a machine without a network too; an address counts only where a
    wildcard listener of the test's own answers on it (so a refusal there is the bind's).
    """
    port = free_port()
    proc, bound, printed = start("--port", str(port))
    try:
        assert bound == port
        assert printed[-1].startswith(f"Reactive Control Sandbox: http://127.0.0.1:{port} ")
        assert not any("reachable at" in line for line in printed), printed
        with urllib.request.urlopen(f"http://127.0.0.1:{bound}/", timeout=10) as r:
            assert r.status == 200
        others = [a for a in ["127.0.0.2", *_local_addresses()] if _tells_wildcard_apart(a)]
        if not others:
            pytest.skip("no IPv4 address but 127.0.0.1 reaches a wildcard listener here")
        for addr in others:
            with socket.socket() as s, pytest.raises(ConnectionRefusedError):
                s.settimeout(5)
                s.connect((addr, bound))
    finally:
        stop(proc, signal.SIGTERM)
    assert proc.returncode == 0


def _local_addresses() -> list[str]:
    """This machine's IPv4 addresses other than 127.0.0.1 (``hostname -I``)."""
    try:
        out = subprocess.run(["hostname", "-I"], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return []
    return [a for a in out.stdout.split() if ":" not in a and a != "127.0.0.1"]


def _tells_wildcard_apart(addr: str) -> bool:
    """A listener on 0.0.0.0 answers on ``addr``: a server bound to 127.0.0.1 alone
    would not, so ``addr`` can show which of the two the server did."""
    with socket.socket() as listener:
        listener.bind(("0.0.0.0", 0))
        listener.listen()
        with socket.socket() as probe:
            probe.settimeout(5)
            try:
                probe.connect((addr, listener.getsockname()[1]))
            except OSError:
                return False
    return True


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
