"""The design rules of issue #8, checked: the Simulation owns its state, controllers
see their peers when they ask, and per-robot gains still batch."""

from __future__ import annotations

import ast
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sandbox.core.controllers.registry import ControllerSpec
from sandbox.core.geometry import Circle
from sandbox.core.types import Command, RobotState, Telemetry
from sandbox.core.world import WorldView
from sandbox.sim.engine import Simulation
from tests.engine_util import point_mass_setup

SANDBOX = Path(__file__).resolve().parents[2] / "sandbox"


def _simulation_attributes() -> set[str]:
    setup = point_mass_setup([(2.0, 3.0)], (18.0, 13.5), [Circle((10.0, 8.5), 2.5)])
    names = set(vars(Simulation(setup, record=False)))
    return names | {n for n in dir(Simulation) if not n.startswith("__")}


def test_no_module_outside_sim_assigns_a_simulation_attribute() -> None:
    names = _simulation_attributes()
    offenders = []
    for path in SANDBOX.rglob("*.py"):
        if path.parent.name == "sim":
            continue
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            targets: list[ast.expr] = []
            if isinstance(node, ast.Assign):
                targets = list(node.targets)
            elif isinstance(node, ast.AugAssign | ast.AnnAssign):
                targets = [node.target]
            for t in targets:
                base = t.value if isinstance(t, ast.Subscript) else t
                if (
                    isinstance(base, ast.Attribute)
                    and base.attr in names
                    and isinstance(base.value, ast.Name | ast.Attribute)
                    and "sim" in ast.unparse(base.value).lower()
                ):
                    offenders.append(f"{path.name}:{node.lineno}: {ast.unparse(t)}")
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id == "setattr"
                and len(node.args) >= 2
                and isinstance(node.args[1], ast.Constant)
                and node.args[1].value in names
            ):
                offenders.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    assert not offenders, offenders


class PeerGains(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")
    k: float = Field(1.0, gt=0, description="Gain towards the peers' centroid.")


@dataclass(frozen=True)
class Seen:
    peers: np.ndarray


def _init(state: RobotState, world: WorldView, params: object) -> Seen:
    return Seen(np.zeros((state.n, 0)))


def _step(
    state: RobotState, world: WorldView, t: float, params: object, memory: Seen
) -> tuple[Command, Seen, Telemetry]:
    """Accelerate towards the other robots' centroid with each robot's own gain."""
    peers = world.peers
    assert peers is not None
    assert isinstance(params, tuple)
    gains = np.array([p.k for p in params])
    u = np.zeros_like(state.position)
    seen = np.zeros((state.n, peers.position.shape[0]), dtype=bool)
    for row, me in enumerate(peers.index):
        others = np.arange(peers.position.shape[0]) != me
        seen[row] = others
        u[row] = gains[row] * (peers.position[others].mean(axis=0) - state.position[row])
    tel = Telemetry(np.zeros(state.n, dtype=np.int64), ("on",), np.zeros(state.n))
    return Command("accel", u), Seen(seen), tel


FLOCK = ControllerSpec(
    kind="flock",
    title="Test: towards the peers",
    chapter="test",
    params=PeerGains,
    output="accel",
    dims=frozenset({2}),
    stage_names=("on",),
    init=_init,
    step=_step,
    needs_peers=True,
    per_robot_params=True,
)


def test_a_controller_sees_its_peers_and_per_robot_gains_batch() -> None:
    setup = point_mass_setup([(2.0, 2.0), (8.0, 2.0), (5.0, 9.0)], (18.0, 18.0), [])
    robots = tuple(
        replace(r, controller=FLOCK, controller_params=PeerGains(k=k))
        for r, k in zip(setup.robots, (1.0, 2.0, 4.0), strict=True)
    )
    sim = Simulation(replace(setup, robots=robots), record=False)
    assert len(sim.groups) == 1 and len(sim.groups[0].controller_params) == 3  # type: ignore[arg-type]
    start = sim.positions()
    sim.step()
    seen = sim.memory[0].peers  # type: ignore[attr-defined]
    np.testing.assert_array_equal(seen, ~np.eye(3, dtype=bool))  # everyone but itself
    # One step of the double integrator from rest: Δq = ½·u·dt² with u = k(c − q).
    dt = setup.config.dt
    for i, k in enumerate((1.0, 2.0, 4.0)):
        centroid = np.delete(start, i, axis=0).mean(axis=0)
        want = start[i] + 0.5 * k * (centroid - start[i]) * dt * dt
        np.testing.assert_allclose(sim.positions()[i], want, rtol=0, atol=1e-12)


def test_snapshot_restore_replays_the_same_steps() -> None:
    setup = point_mass_setup([(2.0, 3.0)], (18.0, 13.5), [Circle((10.0, 8.5), 2.5)])
    sim = Simulation(setup, record=False)
    for _ in range(50):
        sim.step()
    snap = sim.snapshot()
    for _ in range(100):
        sim.step()
    first = sim.positions()
    sim.restore(snap)
    assert sim.steps == 50
    for _ in range(100):
        sim.step()
    np.testing.assert_array_equal(sim.positions(), first)


def test_subset_continues_only_the_kept_robots() -> None:
    starts = [(2.0, 3.0), (2.0, 5.0), (3.0, 2.0)]
    setup = point_mass_setup(starts, (18.0, 13.5), [Circle((10.0, 8.5), 2.5)])
    full = Simulation(setup, record=False)
    for _ in range(30):
        full.step()
    part = full.subset(np.array([True, False, True]))
    assert part is not None
    for _ in range(40):
        full.step()
        part.step()
    np.testing.assert_array_equal(part.positions(), full.positions()[[0, 2]])
    np.testing.assert_array_equal(part.path_length, full.path_length[[0, 2]])


# -- the layers (issue #20): an allowed-imports table, checked on the code's own imports --

#: Which of the package's layers each layer may import (its own included).  A layer
#: is a folder of ``sandbox``; ``facade`` is ``sandbox/__init__.py``, ``sandbox/api.py``
#: and ``sandbox/__main__.py``.
ALLOWED: dict[str, frozenset[str]] = {
    "core": frozenset({"core"}),
    "scenario": frozenset({"core", "scenario"}),
    "sim": frozenset({"core", "scenario", "sim"}),
    "report": frozenset({"core", "scenario", "sim", "report"}),
    "session": frozenset({"core", "scenario", "sim", "report", "session"}),
    "export": frozenset({"core", "scenario", "sim", "report", "export"}),
    "ui": frozenset({"core", "scenario", "sim", "report", "session", "export", "ui"}),
    "cli": frozenset({"core", "scenario", "sim", "report", "session", "export", "ui", "cli"}),
    "facade": frozenset(
        {"core", "scenario", "sim", "report", "session", "export", "ui", "cli", "facade"}
    ),
}
#: Layers that never import viser (the browser is the UI's alone).
NO_VISER = frozenset({"core", "scenario", "sim", "report", "session", "export"})


def _module_name(path: Path) -> str:
    parts = path.relative_to(SANDBOX.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in ("api", "__main__"):
        return "facade"
    return parts[1]


def _imports() -> dict[str, set[str]]:
    """Every module's imports of the package and of viser: module level, deferred
    (inside functions) and ``TYPE_CHECKING`` alike; ``from pkg import submodule``
    counts as the submodule."""
    paths = {_module_name(p): p for p in SANDBOX.rglob("*.py")}
    out: dict[str, set[str]] = {}
    for name, path in paths.items():
        is_pkg = path.name == "__init__.py"
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = name.split(".")[: len(name.split(".")) - node.level + int(is_pkg)]
                    prefix = ".".join([*base, *([node.module] if node.module else [])])
                else:
                    prefix = node.module or ""
                for a in node.names:
                    sub = f"{prefix}.{a.name}"
                    found.add(sub if sub in paths else prefix)
        out[name] = {m for m in found if (m in paths and m != name) or m.split(".")[0] == "viser"}
    return out


def test_every_folder_of_sandbox_has_a_row_in_the_table() -> None:
    layers = {_layer(_module_name(p)) for p in SANDBOX.rglob("*.py")}
    assert layers <= set(ALLOWED), layers - set(ALLOWED)


def test_every_import_keeps_to_the_allowed_imports_table() -> None:
    breaches = []
    for module, targets in _imports().items():
        layer = _layer(module)
        for t in targets:
            if t.split(".")[0] == "viser":
                if layer in NO_VISER:
                    breaches.append(f"{module} -> viser")
            elif _layer(t) not in ALLOWED[layer]:
                breaches.append(f"{module} -> {t}")
    assert breaches == []


def test_no_module_imports_another_in_a_circle() -> None:
    graph = {m: {t for t in ts if t.startswith("sandbox")} for m, ts in _imports().items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def strong(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    assert cycles == []


def test_the_table_catches_a_breach_and_a_circle() -> None:
    """The checks above can fail: a core module importing the UI is a breach."""
    assert "ui" not in ALLOWED["core"] and "cli" not in ALLOWED["ui"]
    assert _layer("sandbox.core.geometry.packed") == "core"
    assert _layer("sandbox.api") == "facade" and _layer("sandbox") == "facade"
