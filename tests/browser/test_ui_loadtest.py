"""The load and fault test script (issue #15 item 5), run briefly.

Two tabs (one Chromium page, one protocol-level client) for about 20 s, a tab
closed every 6 s mid-drag or mid-run: exit 0, no session error, and every closed
tab's session freed (out of the app's list, its thread ended).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.browser_util import require_browser

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.browser


def test_a_short_load_run_is_clean_and_frees_closed_tabs():
    require_browser()
    args = ["--minutes", "0.33", "--sessions", "2", "--pages", "1", "--sample", "5"]
    args += ["--close-every", "6", "--json"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks.loadtest", *args],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert proc.stdout.strip(), proc.stderr
    out = json.loads(proc.stdout)
    assert proc.returncode == 0, (out["first_errors"], out["leaked"], proc.stderr[-2000:])
    assert out["errors"] == 0 and out["first_errors"] == []
    assert out["sessions"] == 2 and out["chromium_pages"] == 1
    assert out["tabs_closed"] >= 1
    assert out["sessions_freed"] == out["tabs_closed"] and out["sessions_leaked"] == 0
    assert all(s["sessions"] >= 1 for s in out["samples"])
    assert out["frames_total"] > 0 and out["rss_peak_mb"] >= out["rss_start_mb"] > 0
