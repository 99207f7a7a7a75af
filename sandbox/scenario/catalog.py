"""Where the built-in scenarios live, how a scenario is named, and which one is the default.

The built-in scenarios are package data: ``sandbox/scenarios/*.json``.  In the
repository that folder is a symbolic link to the top-level ``scenarios/`` (the
files live there, where authors find them); a wheel, an ``--target`` install and
an editable install all carry or reach the same files.  Where a checkout has no
symbolic links (a Windows clone without ``core.symlinks``) the top-level folder
is used directly.

``$REACTIVE_SANDBOX_SCENARIOS``, if set, replaces the built-in folder for
:func:`scenario_files` (the ``list`` command and the browser's dropdown) and is
searched first when a scenario is named without a path.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "DEFAULT_SCENARIO",
    "builtin_dir",
    "builtin_path",
    "default_scenario_path",
    "resolve_scenario",
    "scenario_dir",
    "scenario_files",
]

#: Fig. 2.9/2.10 once the switching controller lands; see issue #3.
DEFAULT_SCENARIO = "ch2_escape_2d.json"
_FALLBACK = "round_obstacle.json"
_ENV = "REACTIVE_SANDBOX_SCENARIOS"


def builtin_dir() -> Path:
    """The scenarios shipped with the package (``sandbox/scenarios``)."""
    package = Path(__file__).resolve().parents[1] / "scenarios"
    if package.is_dir():
        return package
    checkout = Path(__file__).resolve().parents[2] / "scenarios"
    return checkout if checkout.is_dir() else package


def scenario_dir() -> Path:
    """``$REACTIVE_SANDBOX_SCENARIOS`` if set, else :func:`builtin_dir`."""
    env = os.environ.get(_ENV)
    return Path(env) if env else builtin_dir()


def scenario_files() -> list[Path]:
    """Every ``*.json`` in the scenario directory, sorted by name."""
    d = scenario_dir()
    return sorted(d.glob("*.json")) if d.is_dir() else []


def builtin_path(name: str) -> Path | None:
    """The scenario file called ``name`` (``ch2_escape_2d`` or ``ch2_escape_2d.json``).

    Searched in ``$REACTIVE_SANDBOX_SCENARIOS`` (if set), then among the built-in
    scenarios; ``None`` if neither has it.  A name with a folder in it
    (``a/b.json``) is never a built-in.
    """
    if not name or Path(name).name != name or name in (".", ".."):
        return None
    file = name if name.endswith(".json") else f"{name}.json"
    folders = [scenario_dir(), builtin_dir()]
    for folder in dict.fromkeys(folders):
        candidate = folder / file
        if candidate.is_file():
            return candidate
    return None


def resolve_scenario(text: str) -> Path:
    """What a ``SCENARIO`` argument names: an existing file, else a built-in scenario.

    ``run ch2_escape_2d`` and ``validate ch2_escape_2d.json`` work from any folder;
    a file of that name in the current folder wins.  When neither exists the path
    is returned as given, so loading it reports ``file not found``.
    """
    path = Path(text)
    if path.is_file():
        return path
    found = builtin_path(text)
    return found if found is not None else path


def default_scenario_path() -> Path:
    """``ch2_escape_2d.json`` (else ``round_obstacle.json``) in the scenario directory."""
    d = scenario_dir()
    for name in (DEFAULT_SCENARIO, _FALLBACK):
        if (d / name).is_file():
            return d / name
    raise FileNotFoundError(f"no default scenario in {d}")
