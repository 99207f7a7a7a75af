"""Where the built-in scenarios live and which one is the default.

The directory is ``$REACTIVE_SANDBOX_SCENARIOS`` if set, else ``scenarios/`` at
the root of the checkout this package was installed from.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["DEFAULT_SCENARIO", "default_scenario_path", "scenario_dir", "scenario_files"]

#: Fig. 2.9/2.10 once the switching controller lands; see issue #3.
DEFAULT_SCENARIO = "ch2_escape_2d.json"
_FALLBACK = "round_obstacle.json"


def scenario_dir() -> Path:
    env = os.environ.get("REACTIVE_SANDBOX_SCENARIOS")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "scenarios"


def scenario_files() -> list[Path]:
    """Every ``*.json`` in the scenario directory, sorted by name."""
    d = scenario_dir()
    return sorted(d.glob("*.json")) if d.is_dir() else []


def default_scenario_path() -> Path:
    d = scenario_dir()
    for name in (DEFAULT_SCENARIO, _FALLBACK):
        if (d / name).is_file():
            return d / name
    raise FileNotFoundError(f"no default scenario in {d}")
