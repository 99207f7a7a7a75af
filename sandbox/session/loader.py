"""Scenario files as the UI sees them: a catalog of choices and a safe loader.

A file that fails to load never raises out of here into the server: it becomes a
:class:`LoadError` whose message lists the validation faults, which the panel shows
in place of the scene.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sandbox.scenario.catalog import default_scenario_path, scenario_files
from sandbox.session.savefiles import chapter_of, scenario_label
from sandbox.sim.engine import Setup

if TYPE_CHECKING:
    from sandbox.scenario import Scenario

__all__ = [
    "LoadError",
    "Loaded",
    "ScenarioChoice",
    "catalog",
    "default_path",
    "from_setup",
    "load",
    "loaded",
    "with_choice",
]


@dataclass(frozen=True)
class ScenarioChoice:
    """One entry of the ``Scenario`` dropdown: its label and file."""

    label: str
    path: Path


@dataclass(frozen=True)
class Loaded:
    """A scenario ready to simulate.

    Attributes:
        path: the file it came from (``None`` when built in code).
        name: the scenario's short id.
        title: a human title (falls back to the name).
        description: Markdown text for the panel.
        setup: the engine setup, as authored (never edited by the UI).
        data: the file's JSON data, the document the editor changes (``None``
            when built in code: such a scenario cannot be edited or saved).
    """

    path: Path | None
    name: str
    title: str
    description: str
    setup: Setup
    data: dict[str, Any] | None = None


class LoadError(Exception):
    """A scenario file could not be loaded; ``faults`` are one line each."""

    def __init__(self, path: Path, faults: list[str]) -> None:
        self.path = path
        self.faults = faults or ["invalid scenario"]
        super().__init__(f"{path.name}: " + "; ".join(self.faults))

    def markdown(self, shown: int = 12) -> str:
        """The panel's text in place of the scene: the file and its first faults, as
        code spans (shown verbatim, never as HTML)."""
        name = self.path.name.replace("`", "'")
        faults = "\n".join("- `{}`".format(f.replace("`", "'")) for f in self.faults[:shown])
        return f"**Cannot load `{name}`:**\n\n" + faults


def catalog(extra: Path | None = None, workdir: Path | None = None) -> list[ScenarioChoice]:
    """Every scenario file of the scenario directory by chapter, ``extra`` first if not
    in it, then the files saved in ``workdir``.

    Labels are titles (:func:`~sandbox.session.savefiles.scenario_label`); a label that
    two files would share gets the file name (and its folder) appended.
    """
    files = sorted(scenario_files(), key=lambda f: (chapter_of(f) or 99, f.name))
    known = {f.resolve() for f in files}
    entries: list[tuple[str, Path]] = []
    if extra is not None and extra.resolve() not in known:
        entries.append((scenario_label(extra), extra))
        known.add(extra.resolve())
    entries.extend((scenario_label(f), f) for f in files)
    if workdir is not None and workdir.is_dir():
        saved = [f for f in sorted(workdir.glob("*.json")) if f.resolve() not in known]
        entries.extend((scenario_label(f, saved=True), f) for f in saved)
    out: list[ScenarioChoice] = []
    taken: set[str] = set()
    for label, path in entries:
        if label in taken:
            label = f"{label} ({path.parent.name}/{path.name})"
        taken.add(label)
        out.append(ScenarioChoice(label, path))
    return out


def with_choice(choices: list[ScenarioChoice], path: Path) -> list[ScenarioChoice] | None:
    """``choices`` with the file ``path`` (just saved) at the end, labelled as the work
    folder's files are; ``None`` when it is listed already."""
    if any(ch.path.resolve() == path.resolve() for ch in choices):
        return None
    label = scenario_label(path, saved=True)
    if label in {ch.label for ch in choices}:
        label = f"{label} ({path.parent.name}/{path.name})"
    return [*choices, ScenarioChoice(label, path)]


def default_path() -> Path | None:
    """The embedded default scenario, or ``None`` when the catalog has none."""
    try:
        return default_scenario_path()
    except FileNotFoundError:
        files = scenario_files()
        return files[0] if files else None


def load(path: Path) -> Loaded:
    """Load and validate ``path``; any failure becomes :class:`LoadError`."""
    try:
        from sandbox.scenario import ScenarioError, load_scenario
        from sandbox.sim.setup import setup_from_scenario
    except ImportError as e:  # the scenario package is incomplete
        raise LoadError(path, [f"scenario support unavailable: {e}"]) from None
    try:
        scenario = load_scenario(path)
        setup = setup_from_scenario(scenario)
    except ScenarioError as e:
        raise LoadError(path, [str(f) for f in e.faults]) from None
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise LoadError(path, [f"{type(e).__name__}: {e}"]) from None
    return loaded(scenario, setup, path, _data(path))


def _data(path: Path) -> dict[str, Any] | None:
    """The JSON data of a file that just validated (its text as the author wrote it)."""
    try:
        text = path.read_text(encoding="utf-8-sig")
        data = json.loads(text)
    except (OSError, ValueError):  # changed since: edit what was validated instead
        return None
    return data if isinstance(data, dict) else None


def loaded(
    scenario: Scenario, setup: Setup, path: Path | None, data: dict[str, Any] | None = None
) -> Loaded:
    """A validated ``scenario`` (its ``setup`` built) as a :class:`Loaded`; ``data``
    defaults to the scenario's own JSON data."""
    name = str(getattr(scenario, "name", path.stem if path else "scenario"))
    title = getattr(scenario, "title", None) or name
    description = getattr(scenario, "description", None) or ""
    if data is None:
        data = scenario.to_json_data()
    return Loaded(path, name, str(title), str(description), setup, data)


def from_setup(setup: Setup, *, title: str | None = None, description: str = "") -> Loaded:
    """Wrap a setup built in code (tests, benchmarks) as a :class:`Loaded`."""
    return Loaded(None, setup.name, title or setup.name, description, setup)
