"""The committed JSON schema (static/scenario.schema.json) is the one the code makes."""

from __future__ import annotations

import json
from pathlib import Path

from sandbox.scenario import scenario_schema

ROOT = Path(__file__).resolve().parents[2]


def test_committed_schema_is_current() -> None:
    """Scenario files point their ``$schema`` at static/scenario.schema.json."""
    committed = json.loads((ROOT / "static" / "scenario.schema.json").read_text())
    assert committed == scenario_schema(), (
        "run: reactive-sandbox schema > static/scenario.schema.json"
    )
    for path in (ROOT / "scenarios").glob("*.json"):
        ref = json.loads(path.read_text()).get("$schema")
        if ref is not None:
            assert (path.parent / ref).resolve() == (ROOT / "static" / "scenario.schema.json")
