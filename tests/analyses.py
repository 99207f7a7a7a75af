"""``reactive-sandbox analyze --json`` of a scenario file, run once per test session.

``test_regression`` pins the shipped scenarios' reports and ``test_ui_teach`` holds
the default scenario's panel against the same report: one in-process run of the
command (:func:`sandbox.cli.main.main`, stdout captured) serves both.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any

from sandbox.cli.main import main


class Analyses:
    """``analyses[path]``: the ``analyze --json`` document of the file at ``path``."""

    def __init__(self) -> None:
        self._docs: dict[Path, str] = {}

    def __getitem__(self, path: str | Path) -> dict[str, Any]:
        key = Path(path).resolve()
        if key not in self._docs:
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                code = main(["analyze", str(key), "--json"])
            assert code == 0, f"analyze {key} exited {code}"
            self._docs[key] = out.getvalue()
        return json.loads(self._docs[key])  # a fresh copy for each test
