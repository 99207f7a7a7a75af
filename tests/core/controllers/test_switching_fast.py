"""The compiled switching step and barrier kernels give the numpy reference's numbers.

:mod:`sandbox.core.controllers.switching.compiled` and :mod:`sandbox.core.fields.barrier_compiled`
replace ≈ 150 small numpy calls per step; they must not change a single bit of a
trajectory, a memory or a telemetry channel, through every stage switch.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sandbox.core.compiled import AVAILABLE, forced
from sandbox.core.controllers.switching import controller as switching
from sandbox.core.fields.barrier_compiled import log_barrier_sum
from sandbox.core.fields.potentials import repulsive
from sandbox.core.geometry import Distance
from sandbox.core.types import Telemetry
from sandbox.scenario import load_scenario
from sandbox.sim.engine import Simulation
from sandbox.sim.setup import setup_from_scenario

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="numba is not installed")


def test_barrier_kernel_matches_repulsive_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    for m in (0, 1, 3, 8, 9, 17, 40):
        for dim in (2, 3):
            value = rng.uniform(-0.3, 2.0, (4, m)) * 10.0 ** rng.uniform(-3, 0.3, (4, m))
            normal = rng.normal(size=(4, m, dim))
            dist = Distance(value, normal, np.zeros_like(normal))
            with forced(False):
                ref = repulsive(dist, 1.5, 100.0)
            total, grad = log_barrier_sum(value, normal, 0.0, 1.5, 100.0)
            assert np.array_equal(total, ref.value)
            assert np.array_equal(grad, ref.gradient)
            assert np.isinf(total[(value <= 0.0).any(axis=1)]).all()


def _flat(cmd: Any, memory: Any, tel: Telemetry) -> list[np.ndarray]:
    rows = [cmd.value, tel.stage, tel.lyapunov]
    rows += [np.asarray(getattr(memory, f.name)) for f in dataclasses.fields(memory)]
    rows += [tel.scalars[k] for k in sorted(tel.scalars)]
    rows += [tel.points[k] for k in sorted(tel.points)]
    rows += [tel.events[k] for k in sorted(tel.events)]
    return [*rows, *(tel.contours[k] for k in sorted(tel.contours))]


@pytest.mark.parametrize(
    ("name", "windows", "switches", "back"),
    [
        ("ch2_escape_2d.json", ((6.5, 12.0), (23.0, 23.3)), 3, True),
        ("ch2_escape_3d.json", ((20.5, 22.0),), 1, False),
    ],
)
def test_compiled_step_is_the_reference_step(
    name: str, windows: tuple[tuple[float, float], ...], switches: int, back: bool
) -> None:
    """From the same state and memory, both paths give the same bits.

    Compared over windows of time that hold the scenario's switches into stage B
    and one back to stage A (the steps between run compiled only).
    """
    setup = setup_from_scenario(load_scenario(SCENARIOS / name))
    spec = setup.robots[0].controller
    stages: list[np.ndarray] = []

    def both(state: Any, world: Any, t: float, params: Any, memory: Any) -> Any:
        out = switching.step(state, world, t, params, memory)
        if not any(a <= t <= b for a, b in windows):
            return out
        with forced(False):
            ref = switching.step(state, world, t, params, memory)
        for x, y in zip(_flat(*out), _flat(*ref), strict=True):
            assert np.array_equal(x, y, equal_nan=True), f"t = {t}"
        stages.append(out[2].stage)
        return out

    spy = dataclasses.replace(spec, step=both)
    robots = tuple(dataclasses.replace(r, controller=spy) for r in setup.robots)
    sim = Simulation(dataclasses.replace(setup, robots=robots), record=False)
    while sim.t < windows[-1][1]:
        sim.step()
    stage = np.array(stages)
    assert int(((stage[1:] == 1) & (stage[:-1] == 0)).sum()) >= switches  # into stage B
    assert back == ((stage[1:] == 0) & (stage[:-1] == 1)).any()  # and back to stage A
