"""Reading scenario files: JSON text → :class:`Scenario`, or a :class:`ScenarioError`.

Every problem is reported as a fault string ``"<json.path>: <message>"``, e.g.
``obstacles[2].radius: must be > 0``; all faults of a document are reported
together.  Problems before validation have no path: ``file not found``,
``not valid UTF-8 …``, ``line 3, column 5: Expecting ',' delimiter``.  Nothing but
:class:`ScenarioError` escapes these functions for a bad input.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from sandbox.scenario.checks import JsonObject
from sandbox.scenario.faults import faults_from_errors
from sandbox.scenario.limits import LIMITS
from sandbox.scenario.models import FAULTS, Scenario

__all__ = [
    "MAX_REPORTED_FAULTS",
    "SCHEMA_ID",
    "ScenarioError",
    "load_scenario",
    "parse_scenario",
    "scenario_schema",
    "validate_scenario",
]

#: Faults listed by a :class:`ScenarioError`; the rest are counted.
MAX_REPORTED_FAULTS = 100

#: The ``$id`` of the JSON Schema of scenario format v1.
SCHEMA_ID = "urn:reactive-control-sandbox:scenario:v1"


class ScenarioError(Exception):
    """A scenario that cannot be used.

    Attributes:
        faults: one ``"<json.path>: <message>"`` string per problem, at most
            :data:`MAX_REPORTED_FAULTS` of them; when there were more, a last line
            ``"... and N more faults"`` says how many were left out.
        total: how many faults there were in all.
        source: where the scenario came from (a file name or ``<string>``).
    """

    def __init__(self, faults: Sequence[str], source: str = "<string>") -> None:
        faults = list(faults) or ["invalid scenario"]
        self.total = len(faults)
        self.faults: list[str] = faults[:MAX_REPORTED_FAULTS]
        if self.total > MAX_REPORTED_FAULTS:
            self.faults.append(f"... and {self.total - MAX_REPORTED_FAULTS} more faults")
        self.source = source
        super().__init__(self.faults)

    def __str__(self) -> str:
        return "\n".join(f"{self.source}: {f}" for f in self.faults)


def validate_scenario(data: Any, source: str = "<data>") -> Scenario:
    """Validate already-decoded JSON ``data`` (e.g. posted by the UI)."""
    context: dict[str, Any] = {}
    try:
        return Scenario.model_validate(data, context=context)
    except ValidationError as exc:
        found = context.get(FAULTS)
        if not isinstance(found, list):
            found = faults_from_errors(exc.errors(), data)
        raise ScenarioError([str(f) for f in found], source) from None
    except RecursionError:
        raise ScenarioError(["$: the document is nested too deeply"], source) from None
    except Exception as exc:
        message = f"$: internal error while validating: {type(exc).__name__}: {exc}"
        raise ScenarioError([message], source) from None


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parse and validate the JSON ``text`` of a scenario.

    ``NaN``/``Infinity`` (which Python's ``json`` would accept) and keys given twice
    in one object are rejected with their paths.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    try:
        data = json.loads(text, object_pairs_hook=JsonObject.from_pairs)
    except json.JSONDecodeError as exc:
        raise ScenarioError([f"line {exc.lineno}, column {exc.colno}: {exc.msg}"], source) from None
    except RecursionError:
        raise ScenarioError(["the document is nested too deeply"], source) from None
    except ValueError as exc:  # e.g. an integer literal too long to convert
        raise ScenarioError([f"malformed JSON: {exc}"], source) from None
    return validate_scenario(data, source)


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read, parse and validate the scenario file at ``path`` (UTF-8 JSON)."""
    source = os.fspath(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise ScenarioError(["file not found"], source) from None
    except IsADirectoryError:
        raise ScenarioError(["is a directory, not a scenario file"], source) from None
    except PermissionError:
        raise ScenarioError(["permission denied"], source) from None
    except OSError as exc:
        raise ScenarioError([f"cannot read: {exc.strerror or exc}"], source) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError([f"not valid UTF-8 (byte {exc.start}: {exc.reason})"], source) from None
    return parse_scenario(text, source)


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of scenario format v1."""
    schema = Scenario.model_json_schema(by_alias=True)
    schema = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        **schema,
    }
    schema["title"] = "Reactive Control Sandbox scenario, format v1"
    schema["description"] = (
        "A scenario of the Reactive Control Sandbox (reactive robot navigation from the "
        "2010 thesis 'Reactive Control of Autonomous Dynamical Systems'): bounds, "
        "obstacles, targets, robots with their models and controllers, and the run "
        f"settings. Schema id {SCHEMA_ID}. Cross-field rules (coordinate lengths equal "
        "to `dimension`, unique ids, known target ids, robots starting clear of "
        "obstacles, at most 1e7 steps) are enforced by `reactive-sandbox validate`. "
        "Limits: " + "; ".join(f"{what} {value:g}" for what, value in LIMITS.items()) + "."
    )
    return schema
