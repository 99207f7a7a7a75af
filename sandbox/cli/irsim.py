"""``export SCENARIO --irsim OUT.yaml`` and ``import-irsim IN.yaml [--out OUT.json]``.

The conversion is :mod:`sandbox.export.irsim` (export) and
:mod:`sandbox.export.irsim_import` (import).  Both files are written
atomically; what does not map is said on stderr, one ``note:`` line each, and
the imported scenario is validated like any scenario file (exit 2 with the JSON
path of each fault).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sandbox.cli.io import check_out
from sandbox.report.io import UsageError

__all__ = ["export_irsim", "import_irsim"]


def export_irsim(args: argparse.Namespace) -> int:
    """Write the IR-SIM world YAML of ``args.scenario`` to ``args.irsim``."""
    from sandbox.export.irsim import dump_yaml, to_irsim
    from sandbox.scenario import load_scenario
    from sandbox.sim.trace import atomic_output

    out = check_out(args.irsim, (".yaml", ".yml"), flag="--irsim")
    assert out is not None
    scenario = load_scenario(Path(args.scenario))
    try:
        doc = to_irsim(scenario)
    except ValueError as e:
        raise UsageError(str(e)) from None
    header = (
        f"IR-SIM world of the reactive-sandbox scenario {scenario.name!r}"
        f" ({scenario.title or 'untitled'}).\n"
        "Run it with: import irsim; env = irsim.make('" + out.name + "')\n"
        "custom.reactive_sandbox holds what IR-SIM has no key for (controllers, motions);\n"
        "`reactive-sandbox import-irsim` reads it back."
    )
    try:
        with atomic_output(out) as fh:
            fh.write(dump_yaml(doc, header).encode("utf-8"))
    except OSError as e:
        raise UsageError(f"cannot write {out}: {e.strerror or e}") from None
    print(
        f"{out}: IR-SIM world with {len(doc['robot'])} robots, {len(doc.get('obstacle', []))} obstacles"
    )
    return 0


def import_irsim(args: argparse.Namespace) -> int:
    """Read the IR-SIM world ``args.yaml``; print or write the scenario JSON."""
    from sandbox.export.irsim_import import IrsimError, from_irsim, load_yaml
    from sandbox.scenario import ScenarioError, validate_scenario
    from sandbox.sim.trace import atomic_output

    out = check_out(args.out, (".json",))
    source = Path(args.yaml)
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UsageError(f"{source}: file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise UsageError(f"{source}: cannot read it: {getattr(e, 'strerror', None) or e}") from None
    try:
        data, notes = from_irsim(load_yaml(text), fallback_name=source.stem)
    except IrsimError as e:
        for fault in e.faults:
            print(f"{source}: {fault}", file=sys.stderr)
        return 2
    for note in notes:
        print(f"{source}: note: {note}", file=sys.stderr)
    try:
        validate_scenario(data, str(source))
    except ScenarioError as e:
        for fault in e.faults:
            print(f"{source}: imported scenario: {fault}", file=sys.stderr)
        return 2
    text_out = json.dumps(data, indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    if out is None:
        sys.stdout.write(text_out)
        return 0
    try:
        with atomic_output(out) as fh:
            fh.write(text_out.encode("utf-8"))
    except OSError as e:
        raise UsageError(f"cannot write {out}: {e.strerror or e}") from None
    print(f"{out}: {len(data['robots'])} robots, {len(data['obstacles'])} obstacles")
    return 0
