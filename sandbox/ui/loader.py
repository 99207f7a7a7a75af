"""Scenario files as the UI sees them: a catalog of choices and a safe loader.

A file that fails to load never raises out of here into the server: it becomes a
:class:`LoadError` whose message lists the validation faults, which the panel shows
in place of the scene.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sandbox.scenario.catalog import default_scenario_path, scenario_files
from sandbox.sim.engine import Setup

__all__ = [
    "LoadError",
    "Loaded",
    "ScenarioChoice",
    "catalog",
    "default_path",
    "from_setup",
    "load",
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
    """

    path: Path | None
    name: str
    title: str
    description: str
    setup: Setup


class LoadError(Exception):
    """A scenario file could not be loaded; ``faults`` are one line each."""

    def __init__(self, path: Path, faults: list[str]) -> None:
        self.path = path
        self.faults = faults or ["invalid scenario"]
        super().__init__(f"{path.name}: " + "; ".join(self.faults))


def catalog(extra: Path | None = None) -> list[ScenarioChoice]:
    """Every scenario file in the scenario directory, ``extra`` first if not in it.

    Labels are file names; a name clash with ``extra`` gets its parent folder.
    """
    files = scenario_files()
    out: list[ScenarioChoice] = []
    if extra is not None and all(f.resolve() != extra.resolve() for f in files):
        label = extra.name
        if any(f.name == label for f in files):
            label = f"{extra.parent.name}/{extra.name}"
        out.append(ScenarioChoice(label, extra))
    out.extend(ScenarioChoice(f.name, f) for f in files)
    return out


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
    name = str(getattr(scenario, "name", path.stem))
    title = getattr(scenario, "title", None) or name
    description = getattr(scenario, "description", None) or ""
    return Loaded(path, name, str(title), str(description), setup)


def from_setup(setup: Setup, *, title: str | None = None, description: str = "") -> Loaded:
    """Wrap a setup built in code (tests, benchmarks) as a :class:`Loaded`."""
    return Loaded(None, setup.name, title or setup.name, description, setup)
