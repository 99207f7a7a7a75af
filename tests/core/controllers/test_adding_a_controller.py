"""Adding a controller is its own module plus one registry entry (issue #8's "done when").

A small controller is defined here (its params model, init and step) and
registered in a fresh interpreter by adding one entry to the registry, before
anything else is imported — exactly what one line in
``sandbox/core/controllers/__init__.py`` does.  With no other edit it is in the
scenario schema's union, in the controller options the browser's dropdown lists,
in ``analyze`` (its declared conditions and field), it runs, and the overlays it
declares (a marker at its telemetry point, rings about the obstacles) are in the
browser's overlay source and legend.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

SCRIPT = textwrap.dedent(
    '''
    import json
    import numpy as np
    from pydantic import BaseModel, ConfigDict, Field

    from sandbox.core import controllers
    from sandbox.core.controllers.channels import ClearanceRings, Marker, Ring, point
    from sandbox.core.controllers.registry import ControllerSpec, FieldSpec
    from sandbox.core.types import Command, Telemetry


    class SpringParams(BaseModel):
        """u = −2k1(q − qg) − ξv: a spring to the goal, no obstacles."""

        model_config = ConfigDict(frozen=True, extra="forbid")
        k1: float = Field(0.5, gt=0, le=100, description="Spring gain k1.")
        xi: float = Field(2.0, gt=0, le=100, description="Damping ξ.")


    def init(state, world, params):
        return None


    def step(state, world, t, params, memory):
        e = state.position - world.goal
        u = -2.0 * params.k1 * e - params.xi * state.velocity
        v = params.k1 * np.sum(e * e, axis=1) + 0.5 * np.sum(state.velocity**2, axis=1)
        tel = Telemetry(stage=np.zeros(state.n, dtype=np.int64), stage_names=("spring",),
                        lyapunov=v, points={"midpoint": 0.5 * (state.position + world.goal)})
        return Command("accel", u), None, tel


    SPEC = ControllerSpec(
        kind="spring", title="Test spring", chapter="tests", params=SpringParams,
        output="accel", dims=frozenset({2, 3}), stage_names=("spring",), init=init,
        step=step, field=lambda p: FieldSpec(p.k1, 1e-9, 1e-3, {"k1": "k1"}),
        conditions=("remark-2.3.2-3",),
        channels=(point("midpoint", "spring midpoint (test)", (10, 20, 30)),),
        overlays=(
            Marker("midpoint"),
            ClearanceRings("spring reach", lambda p: (Ring(2.0 * p.k1, "reach"),), (1, 2, 3)),
        ),
    )
    controllers.CONTROLLERS[SPEC.kind] = SPEC  # the one registry line

    from sandbox.report.analysis import analyze_setup
    from sandbox.scenario.load import load_scenario, parse_scenario, scenario_schema
    from sandbox.sim.setup import setup_from_scenario
    from sandbox.ui.panel import controller_options

    schema = json.dumps(scenario_schema())
    doc = json.loads(open("scenarios/open_field.json").read())
    for r in doc["robots"]:
        r["controller"] = {"kind": "spring", "k1": 0.25}
    setup = setup_from_scenario(parse_scenario(json.dumps(doc)), duration=20.0)
    analysis = analyze_setup(setup)
    from sandbox.sim.engine import Simulation
    sim = Simulation(setup)
    for _ in range(200):
        sim.step()

    from sandbox.session.loader import from_setup
    from sandbox.ui.overlay_source import OverlaySource
    from sandbox.session.state import SessionState
    from sandbox.report.style import Scale
    from sandbox.ui.teach import legend
    doc = json.loads(open("scenarios/round_obstacle.json").read())
    for r in doc["robots"]:
        r["controller"] = {"kind": "spring", "k1": 0.25}
    setup = setup_from_scenario(parse_scenario(json.dumps(doc)), duration=20.0)
    state = SessionState([], from_setup(setup, title="spring"))
    state.sim.step()
    items = OverlaySource().items(state, Scale(20.0))
    mid = next(i for i in items if i.key == "0/midpoint")
    ring = next(i for i in items if i.key.startswith("rings/"))
    radius = float(np.linalg.norm(ring.points[0, 0, :2]))
    print(json.dumps({
        "in_schema": '"spring"' in schema and "SpringController" in schema,
        "options": controller_options(),
        "conditions": [c["id"] for c in analysis["conditions"]],
        "field_k1": analysis["field"]["k1"],
        "steps": sim.steps,
        "overlay_keys": sorted(i.key for i in items),
        "marker": [mid.kind, list(mid.color), mid.label, [float(c) for c in mid.position[:2]]],
        "start_goal": [list(map(float, setup.robots[0].x0[:2])),
                       list(map(float, state.sim.goals()[0]))],
        "ring": [ring.key, radius, float(setup.robots[0].model_params.radius)],
        "obstacle_radius": float(setup.world.obstacles[0].shape.radius),
        "in_legend": "spring midpoint" in legend() and "spring reach" in legend(),
    }))
    '''
)


def test_a_controller_defined_here_reaches_schema_ui_and_analysis():
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["in_schema"]
    assert "spring" in got["options"]
    assert got["conditions"] == ["remark-2.3.2-3"]  # declared by its spec only
    assert got["field_k1"] == 0.25
    assert got["steps"] == 200
    # Its declared overlays reach the browser's overlay source and legend, no UI edit.
    assert got["overlay_keys"] == ["0/midpoint", "rings/0/0/0"]
    kind, color, label, where = got["marker"]
    assert (kind, color, label) == ("dot", [10, 20, 30], "spring midpoint")
    (start, goal) = got["start_goal"]
    assert where == [0.5 * (s + g) for s, g in zip(start, goal, strict=True)]  # step 1 saw x0
    key, radius, robot_radius = got["ring"]
    assert key == "rings/0/0/0"
    assert abs(radius - (got["obstacle_radius"] + robot_radius + 0.5)) < 1e-3  # 2·k1 = 0.5
    assert got["in_legend"]
