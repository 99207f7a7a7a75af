"""``reactive-sandbox analyze`` and ``reactive-sandbox basin`` (the README's command line).

``analyze SCENARIO [--robot ID] [--json]``: stationary points of the field the
robot sees at ``t = 0`` (its target, radius and the field gains ``k1``, ``k2``,
``D`` of :func:`~sandbox.core.analysis.field.field_gains`; pfm's defaults, said
so, for controllers without them), Theorem 2.2.1's curvature test at each, the
centripetal threshold ``Pc`` and the share of the free space in the region of
attraction ``M`` (Lemma 2.3.3), and the theorem conditions that apply to the
robot's controller and model.  When the goal lies inside a repelling region the
lemma does not apply: ``region_of_attraction`` is ``null`` and
``region_of_attraction_reason`` says why (it is ``null`` otherwise).

``basin``: see :mod:`sandbox.cli.basin`.

Numbers the analysis cannot use (``D = 1e-200``: ``D²`` underflows; more
obstacles than memory allows; a numeric failure in the stationary-point search)
exit 2 with a message naming the gains' JSON paths (``robots[0].controller.D``)
and the cause.  When only the theorem conditions fail numerically, the rest is
still reported: ``conditions`` is empty, ``conditions_error`` says why (it is
``null`` otherwise) and a warning naming the gains goes to stderr.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from sandbox.report.analysis import analyze_setup, gain_paths
from sandbox.report.io import strict_dumps

__all__ = ["analyze"]


def _fmt_vec(v: list[float]) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in v) + ")"


def _print_text(doc: dict[str, Any]) -> None:
    f = doc["field"]
    print(f"{doc['scenario']}: robot {doc['robot']} ({doc['controller']})")
    missing = f["pfm_defaults"]
    note = (
        f"  [pfm defaults for {', '.join(missing)}: {doc['controller']} has no such gain]"
        if missing
        else ""
    )
    derived = [f"{k} = {v}" for k, v in f["gain_sources"].items() if v not in (k, "default")]
    if derived:
        note += f"  [{', '.join(derived)}]"
    print(
        f"  field: goal {_fmt_vec(f['goal'])}, k1 = {f['k1']:g}, k2 = {f['k2']:g}, "
        f"D = {f['D']:g}, R = {f['radius']:g}{note}"
    )
    pts = doc["stationary_points"]
    print(f"Stationary points ({len(pts)}, goal excluded):")
    if not pts:
        print("  none")
    for p in pts:
        ev = ", ".join(f"{x:.4f}" for x in p["eigenvalues"])
        line = f"  {p['kind']:<14} at {_fmt_vec(p['position'])}  P = {p['potential']:.4f}  "
        if p["smooth"]:
            line += f"eig(−∇²P) = [{ev}]"
        else:
            line += "kink: P is not differentiable here (a sharp concave corner)"
        if p["curvature_test"] is not None:
            line += (
                f"  Thm 2.2.1: kaq = {p['kaq']:.4f}, krq = {p['krq']:.4f} → {p['curvature_test']}"
            )
        print(line)
    pc = doc["centripetal_threshold"]
    roa = doc["region_of_attraction"]
    pc_text = ": none (no local minimum)" if pc is None else f" = {pc:.4f}"
    if roa is None:
        print(f"Centripetal threshold Pc{pc_text}")
        print(f"Region of attraction: none; {doc['region_of_attraction_reason']}")
    elif pc is None:
        print(f"Centripetal threshold Pc{pc_text}; M = all collision-free states")
    else:
        print(
            f"Centripetal threshold Pc{pc_text}; at rest M = {{P < Pc}} covers "
            f"{roa['fraction_of_free_space']:.1%} of the free space"
        )
    print("Conditions:")
    if doc.get("conditions_error"):
        print(f"  none: {doc['conditions_error']}")
    for c in doc["conditions"]:
        mark = "holds" if c["holds"] else "FAILS"
        print(f"  [{mark}] {c['id']}: {c['statement']}")
        print(f"          {c['detail']}")


def analyze(args: argparse.Namespace) -> int:
    """``reactive-sandbox analyze``; 0 on success (2 via UsageError/ScenarioError)."""
    from sandbox.scenario import load_scenario
    from sandbox.sim.setup import setup_from_scenario

    scenario = load_scenario(Path(args.scenario))
    setup = setup_from_scenario(scenario)
    doc = analyze_setup(setup, getattr(args, "robot", None))
    if doc.get("conditions_error"):
        index = [r.id for r in setup.robots].index(doc["robot"])
        paths = gain_paths(index, setup.robots[index].controller_params)
        where = ", ".join(dict.fromkeys(paths.values()))
        print(f"warning: {where}: {doc['conditions_error']}", file=sys.stderr)
    if getattr(args, "json", False):
        print(strict_dumps(doc))
    else:
        _print_text(doc)
    return 0
