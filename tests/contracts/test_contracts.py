"""One contract test over every registry (in the spirit of dm_control's suite test).

Every registered controller (:data:`sandbox.core.controllers.CONTROLLERS`), shipped
scenario (``scenarios/*.json``), robot model (:data:`sandbox.core.robots.models.MODELS`)
and obstacle shape (:data:`sandbox.scenario.parts.SHAPE_DIMS`) is a parameter here:
adding one to its registry adds it to these tests, and it must keep the contracts
every other one keeps.

- A controller: every telemetry channel its step emits (run through
  :class:`~sandbox.sim.engine.Simulation` on its own shipped scenarios) is declared in
  its spec, with the batch shape of its kind; every gain an applicable theorem
  condition reads is in its params model, and every such condition applies on its
  default gains; the params model is a frozen pydantic model with a default for
  every gain, and has the gains CONTRACTS.md names.
- A shipped scenario: it validates, round-trips through its JSON, and has its
  regression fixtures (``tests/data/regression``, as tests/contracts/test_regression.py names
  them: its trace, ``run_<name>.json`` and ``analyze_<name>.json``).
- A robot model: a frozen params model with defaults, in the scenario format's
  unions, and a one-robot scenario of every dimension it supports validates and runs.
- An obstacle shape: in the schema, builds to a core shape of its dimension, is
  rejected in the other dimension, and a robot starting inside it is rejected.
"""

from __future__ import annotations

import inspect
import json
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any, get_args

import numpy as np
import pytest
from pydantic import BaseModel, ValidationError

from sandbox.core import compiled
from sandbox.core.analysis.conditions.base import CONDITIONS, ConditionInputs
from sandbox.core.controllers import CONTROLLERS
from sandbox.core.controllers.channels import Channel, ChannelKind
from sandbox.core.robots.limits import StepUsage
from sandbox.core.robots.models import MODELS
from sandbox.core.types import Telemetry
from sandbox.scenario import (
    ScenarioError,
    build_shape,
    load_scenario,
    parse_scenario,
    scenario_schema,
)
from sandbox.scenario.kinds import CONTROLLER_CLASSES, MODEL_CLASSES, START_CLASSES
from sandbox.scenario.parts import SHAPE_DIMS
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario
from sandbox.sim.stats import with_usage

ROOT = Path(__file__).resolve().parents[2]
SCENARIO_FILES = sorted((ROOT / "scenarios").glob("*.json"))
REGRESSION = Path(__file__).resolve().parents[1] / "data" / "regression"
#: Engine steps run per scenario for the telemetry contract.
STEPS = 10
#: The gains CONTRACTS.md ("Scenario file", Controller kinds) promises, at least.
CONTRACT_GAINS: Mapping[str, frozenset[str]] = {
    "pfm": frozenset({"k1", "k2", "D", "xi"}),
    "switching": frozenset({"k1", "k2", "D", "xi", "ka", "gamma", "sigma", "delta", "epsilon"}),
    "time_varying": frozenset({"ka", "kr", "k", "D", "Ds", "rf", "lambda1", "lambda2"}),
    "tracking": frozenset({"ka", "kr", "D", "xi", "epsilon"}),
    "polar": frozenset({"k", "ko", "D", "Do"}),
}
#: One obstacle of every shape, centred on (5, 5[, 5]) inside a 10 m box.
SHAPE_EXAMPLES: Mapping[str, dict[str, Any]] = {
    "circle": {"center": [5, 5], "radius": 1},
    "rectangle": {"center": [5, 5], "size": [2, 1], "angle": 0.3},
    "polygon": {"vertices": [[4, 4], [6, 4], [6, 6], [4, 6]]},
    "sphere": {"center": [5, 5, 5], "radius": 1},
    "box": {"center": [5, 5, 5], "size": [2, 1, 1]},
}


def _controller_kinds(path: Path) -> set[str]:
    """The controller kinds a scenario file's robots run (raw JSON, not validated)."""
    try:
        doc = json.loads(path.read_text())
        return {r["controller"]["kind"] for r in doc["robots"]}
    except (ValueError, KeyError, TypeError):
        return set()


#: Controller kind → the shipped scenarios that run it.
SHIPPED: Mapping[str, list[Path]] = {
    kind: [p for p in SCENARIO_FILES if kind in _controller_kinds(p)] for kind in CONTROLLERS
}


@cache
def _engine_scalars() -> frozenset[str]:
    """Scalars the engine adds to a step's telemetry (the model's usage, not the law's)."""
    one = np.ones(1)
    bare = Telemetry(stage=np.zeros(1, dtype=np.int64), stage_names=(), lyapunov=one)
    usage = StepUsage(turn_rate=one, wheel_speed=one, active=np.zeros((1, 4), dtype=bool))
    return frozenset(with_usage(bare, usage).scalars)


def _shape_ok(kind: ChannelKind, shape: tuple[int, ...], n: int, dim: int) -> bool:
    """Whether a channel of ``kind`` has the batch shape its kind says, for ``n`` robots."""
    if kind == "point":
        return shape == (n, dim)
    if kind == "segments":  # (N, K, 2, dim)
        return len(shape) == 4 and shape[0] == n and shape[2:] == (2, dim)
    return shape == (n,)


def _emitted(tel: Telemetry, n: int, dim: int) -> set[tuple[str, str]]:
    """The ``(kind, name)`` channels in a step's telemetry, the engine's scalars aside;
    each checked for its batch shape."""
    out = set()
    for kind in get_args(ChannelKind):
        for name, value in Channel("", kind, "").table(tel).items():
            if kind == "scalar" and name in _engine_scalars():
                continue
            shape = np.shape(value)
            assert _shape_ok(kind, shape, n, dim), f"{kind} {name!r} has shape {shape}"
            out.add((kind, name))
    return out


def _is_gain(params: type[BaseModel], name: str) -> bool:
    """A field of the params model, or a derived gain (a public property of it)."""
    if name in params.model_fields:
        return True
    return not name.startswith("_") and isinstance(
        inspect.getattr_static(params, name, None), property
    )


def _applicable(kind: str) -> list[str]:
    """The conditions that apply to controller ``kind``: its own and the models'."""
    anyone = [c.id for c in CONDITIONS.values() if c.any_controller]
    return [*CONTROLLERS[kind].conditions, *anyone]


# -- controllers ----------------------------------------------------------------


@pytest.mark.parametrize("kind", sorted(CONTROLLERS))
def test_every_telemetry_channel_a_step_emits_is_declared(kind: str) -> None:
    spec = CONTROLLERS[kind]
    assert SHIPPED[kind], f"controller {kind!r} runs in no shipped scenario"
    declared = {(c.kind, c.name) for c in spec.channels}
    undeclared: dict[str, set[tuple[str, str]]] = {}
    for path in SHIPPED[kind]:
        scenario = load_scenario(path)
        sim = Simulation(setup_from_scenario(scenario, duration=1.0), record=False)
        for _ in range(STEPS):
            sim.step()
            for group, tel in zip(sim.groups, sim.telemetry, strict=True):
                if group.controller.kind != kind:
                    continue
                assert tel is not None, f"{path.name}: the step reported no telemetry"
                assert tel.stage_names == spec.stage_names, path.name
                n = len(group.members)
                assert tel.stage.shape == (n,) and tel.lyapunov.shape == (n,), path.name
                extra = _emitted(tel, n, scenario.dimension) - declared
                if extra:
                    undeclared.setdefault(path.name, set()).update(extra)
    assert not undeclared, f"{kind} emits channels its spec does not declare: {undeclared}"


#: Steps of each shipped scenario run twice, compiled and numpy, for the comparison below.
COMPARED_STEPS = 200


def _run(path: Path, compiled_on: bool) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Positions, velocities and every group's V after :data:`COMPARED_STEPS` steps."""
    with compiled.forced(compiled_on):
        sim = Simulation(setup_from_scenario(load_scenario(path), duration=60.0), record=False)
        lyap = []
        for _ in range(COMPARED_STEPS):
            sim.step()
            lyap += [np.asarray(t.lyapunov) for t in sim.telemetry if t is not None]
        return sim.positions(), sim.velocities(), lyap


@pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")
@pytest.mark.parametrize("kind", sorted(CONTROLLERS))
def test_a_controllers_compiled_step_is_its_numpy_step_bit_for_bit(kind: str) -> None:
    """Where a controller (or a kernel its step calls) is compiled, the run is the same
    to the last bit as with numba off, on every shipped scenario that runs it."""
    for path in SHIPPED[kind]:
        fast, slow = _run(path, True), _run(path, False)
        np.testing.assert_array_equal(fast[0], slow[0], err_msg=f"{path.name}: positions")
        np.testing.assert_array_equal(fast[1], slow[1], err_msg=f"{path.name}: velocities")
        assert len(fast[2]) == len(slow[2])
        for a, b in zip(fast[2], slow[2], strict=True):
            np.testing.assert_array_equal(a, b, err_msg=f"{path.name}: V")


@pytest.mark.parametrize("kind", sorted(CONTROLLERS))
def test_every_gain_an_applicable_condition_reads_is_in_the_params_model(kind: str) -> None:
    spec = CONTROLLERS[kind]
    for cid in _applicable(kind):
        assert cid in CONDITIONS, f"{kind} lists condition {cid!r}, which is not registered"
        condition = CONDITIONS[cid]
        missing = [g for g in condition.reads if not _is_gain(spec.params, g)]
        assert not missing, f"{cid} reads {missing}, which {spec.params.__name__} lacks"
        if condition.uses_field:
            fs = spec.field(spec.params())
            assert fs is not None and not fs.indicative, f"{cid} reads {kind}'s field"


@pytest.mark.parametrize("kind", sorted(CONTROLLERS))
def test_every_listed_condition_applies_on_the_default_gains(kind: str) -> None:
    """As ``analyze`` builds its inputs: the numeric gains plus the parameter object."""
    spec = CONTROLLERS[kind]
    params = spec.params()
    gains = {k: v for k, v in params.model_dump().items() if isinstance(v, int | float)}
    dim = min(spec.dims)
    for cid in _applicable(kind):
        condition = CONDITIONS[cid]
        model_kind = sorted(condition.models)[0] if condition.models else "double_integrator"
        inputs = ConditionInputs(
            controller=kind,
            gains=gains,
            model_kind=model_kind,
            model={"radius": 0.5, "max_speed": 2.0, "max_accel": None},
            shapes=(),
            bounds=(np.zeros(dim), np.full(dim, 10.0)),
            goal=np.full(dim, 8.0),
            start=np.full(dim, 2.0),
            params=params,
        )
        assert condition.applies(inputs), f"{cid} vanishes for {kind} on its default gains"


@pytest.mark.parametrize("kind", sorted(CONTROLLERS))
def test_the_params_model_is_frozen_with_a_default_for_every_gain(kind: str) -> None:
    params = CONTROLLERS[kind].params
    assert isinstance(params, type) and issubclass(params, BaseModel)
    assert params.model_config.get("frozen") is True, f"{params.__name__} is not frozen"
    required = [n for n, f in params.model_fields.items() if f.is_required()]
    assert not required, f"{params.__name__} has no default for {required}"
    default = params()
    name = next(iter(params.model_fields))
    with pytest.raises(ValidationError):
        setattr(default, name, getattr(default, name))
    assert params(**default.model_dump()) == default
    assert kind in CONTROLLER_CLASSES


@pytest.mark.parametrize("kind", sorted(CONTRACT_GAINS))
def test_the_params_model_has_the_gains_the_contract_names(kind: str) -> None:
    params = CONTROLLERS[kind].params
    missing = sorted(CONTRACT_GAINS[kind] - set(params.model_fields))
    assert not missing, f"CONTRACTS.md promises {kind} gains {missing}; {params.__name__} lacks"


# -- shipped scenarios ------------------------------------------------------------


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=lambda p: p.stem)
def test_a_shipped_scenario_validates_and_round_trips(path: Path) -> None:
    scenario = load_scenario(path)
    assert parse_scenario(json.dumps(scenario.to_json_data())) == scenario
    assert scenario.robots, f"{path.name} has no robot"


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=lambda p: p.stem)
def test_a_shipped_scenario_has_its_regression_fixtures(path: Path) -> None:
    from tests.contracts.test_regression import missing_fixtures

    missing = missing_fixtures(path.stem)
    assert not missing, f"{path.name} lacks regression fixtures: {', '.join(missing)}"


# -- robot models -----------------------------------------------------------------


def _one_robot(model: str, dim: int, controller: str) -> dict[str, Any]:
    start: dict[str, Any] = {"position": [1.0] * dim}
    if "speed" in START_CLASSES[model].model_fields:
        start["speed"] = 0.5  # a dynamic unicycle's compensator divides by the speed
    return {
        "version": 1,
        "name": f"contract-{model.replace('_', '-')}",
        "dimension": dim,
        "bounds": {"min": [0] * dim, "max": [10] * dim},
        "obstacles": [],
        "targets": [{"id": "goal", "position": [8.0] * dim}],
        "robots": [
            {
                "id": "r1",
                "model": {"kind": model},
                "start": start,
                "target": "goal",
                "controller": {"kind": controller},
            }
        ],
    }


@pytest.mark.parametrize("kind", sorted(MODELS))
def test_a_robot_model_is_in_the_format_and_runs(kind: str) -> None:
    spec = MODELS[kind]
    params = spec.params
    assert params.model_config.get("frozen") is True, f"{params.__name__} is not frozen"
    assert not [n for n, f in params.model_fields.items() if f.is_required()]
    assert kind in MODEL_CLASSES and kind in START_CLASSES
    for dim in sorted(spec.dims):
        drivers = [
            c
            for c, cspec in CONTROLLERS.items()
            if cspec.incompatibility(kind, frozenset(spec.accepts), dim) is None
        ]
        assert drivers, f"no registered controller drives a {dim}-D {kind}"
        scenario = parse_scenario(json.dumps(_one_robot(kind, dim, drivers[0])))
        sim = Simulation(setup_from_scenario(scenario, duration=1.0), record=False)
        for _ in range(STEPS):
            sim.step()
        assert np.all(np.isfinite(sim.positions())) and sim.steps == STEPS


def test_the_conditions_name_registered_robot_models() -> None:
    for condition in CONDITIONS.values():
        assert condition.models is None or condition.models <= set(MODELS), condition.id


# -- obstacle shapes --------------------------------------------------------------


def test_every_shape_has_an_example_here() -> None:
    assert set(SHAPE_EXAMPLES) == set(SHAPE_DIMS)


def _with_obstacle(shape: str, dim: int, start: float = 1.0) -> dict[str, Any]:
    doc = _one_robot("double_integrator", dim, "pfm" if dim == 2 else "switching")
    doc["obstacles"] = [{"id": "o1", "shape": shape, **SHAPE_EXAMPLES[shape]}]
    doc["robots"][0]["start"] = {"position": [start] * dim}
    return doc


@pytest.mark.parametrize("shape", sorted(SHAPE_DIMS))
def test_an_obstacle_shape_validates_builds_and_blocks_a_start(shape: str) -> None:
    dim = SHAPE_DIMS[shape]
    schema = json.dumps(scenario_schema())
    assert f'"const": "{shape}"' in schema, f"{shape} is not in the JSON Schema"
    scenario = parse_scenario(json.dumps(_with_obstacle(shape, dim)))
    core = build_shape(scenario.obstacles[0])
    assert core.dim == dim
    assert float(core.distance(np.full((1, dim), 5.0)).value[0]) < 0.0  # its centre is inside
    with pytest.raises(ScenarioError, match=r"robots\[0\]\.start\.position: .*obstacle o1"):
        parse_scenario(json.dumps(_with_obstacle(shape, dim, start=5.0)))
    other = 5 - dim  # 2 ↔ 3
    with pytest.raises(ScenarioError, match=r"obstacles\[0\]\.shape: a .* is \d-D"):
        parse_scenario(json.dumps(_with_obstacle(shape, other)))
