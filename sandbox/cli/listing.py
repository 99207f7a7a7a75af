"""``reactive-sandbox list [--json]``: the built-in scenarios, controllers and robot models.

Each scenario row gives what ``run``/``serve`` accept for it (the bare name for
a built-in scenario, else its path), its title and its ``name``; ``--json`` adds
the file and its path.
"""

from __future__ import annotations

import argparse
from typing import Any

from sandbox.report.io import strict_dumps

__all__ = ["list_command"]


def list_command(args: argparse.Namespace) -> int:
    """Print the scenarios (file, name, title, what ``run`` accepts), controllers and models."""
    from sandbox.core.controllers import CONTROLLERS
    from sandbox.core.robots.models import MODELS
    from sandbox.scenario import ScenarioError, load_scenario
    from sandbox.scenario.catalog import builtin_path, scenario_files

    scenarios = []
    for path in scenario_files():
        # What ``run``/``serve`` accept: the bare name when it finds this very file.
        found = builtin_path(path.stem)
        accepts = path.stem if found is not None and found == path else str(path)
        entry: dict[str, Any] = {"file": path.name, "path": str(path), "run": accepts}
        try:
            sc = load_scenario(path)
            entry.update(name=sc.name, title=sc.title)
        except ScenarioError as e:
            entry["error"] = e.faults[0] if e.faults else "invalid"
        scenarios.append(entry)
    controllers = [
        {"kind": c.kind, "title": c.title, "chapter": c.chapter, "output": c.output}
        for c in CONTROLLERS.values()
    ]
    models = [{"kind": m.kind, "title": m.title} for m in MODELS.values()]
    if args.json:
        print(strict_dumps({"scenarios": scenarios, "controllers": controllers, "models": models}))
        return 0
    folder = scenario_files()[0].parent if scenarios else None
    print(
        f"Scenarios (in {folder}; run or serve them by the first column):"
        if folder
        else "Scenarios: none found"
    )
    width = max((len(s["run"]) for s in scenarios), default=0)
    for s in scenarios:
        label = s.get("title") or s.get("name") or ""
        extra = f"  [{s['name']}]" if s.get("name") else ""
        text = f"{label}{extra}" if "error" not in s else f"invalid: {s['error']}"
        print(f"  {s['run']:<{width}}  {text}")
    print("Controllers:")
    for c in controllers:
        print(f"  {c['kind']:<14} {c['title']}  [{c['chapter']}]")
    print("Robot models:")
    for m in models:
        print(f"  {m['kind']:<20} {m['title']}")
    return 0
