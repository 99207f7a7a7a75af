"""``field_gains``: one rule for the gains of the field, used by analyze, basin maps and UI."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pydantic import BaseModel

from sandbox.core.analysis.conditions.base import ConditionInputs
from sandbox.core.analysis.field import FIELD_DEFAULTS, field_gain_sources, field_gains
from sandbox.core.controllers import get_controller
from sandbox.core.geometry import Circle
from sandbox.report.field_grid import compute_field
from sandbox.sim.batch import PFM_DEFAULTS, field_for_robot
from tests.engine_util import point_mass_setup


def _params(kind: str) -> BaseModel:
    return get_controller(kind).params()


class Unregistered(BaseModel):
    k1: float = 2.0
    k2: float = 50.0
    D: float = 3.0


@pytest.mark.parametrize(
    ("params", "kind", "gains", "defaulted", "sources"),
    [
        (_params("pfm"), None, {"k1": 1.0, "k2": 100.0, "D": 1.5}, (),
         {"k1": "k1", "k2": "k2", "D": "D"}),
        (_params("tracking"), None, {"k1": 50.0, "k2": 20.0, "D": 1.0}, (),
         {"k1": "ka/2", "k2": "kr", "D": "D"}),
        # Ch. 5 has no potential: an indicative field with Do and the default gains.
        (_params("polar"), None, {"k1": 1.0, "k2": 100.0, "D": 1.0}, ("k1", "k2"),
         {"k1": "default", "D": "Do"}),
        (Unregistered(), None, FIELD_DEFAULTS, ("k1", "k2", "D"), {"k1": "default"}),
        (object(), None, FIELD_DEFAULTS, ("k1", "k2", "D"), {"D": "default"}),
        ({"ka": 6.0, "kr": 2.0, "D": 2.0}, "tracking", {"k1": 3.0, "k2": 2.0, "D": 2.0}, (),
         {"D": "D"}),
    ],
    ids=["pfm", "tracking", "polar", "unregistered", "none", "mapping"],
)  # fmt: skip
def test_the_field_is_the_specs(params, kind, gains, defaulted, sources):
    got, missing = field_gains(params, kind)
    assert got == gains and missing == defaulted
    assert sources.items() <= field_gain_sources(params, kind).items()
    assert PFM_DEFAULTS == FIELD_DEFAULTS == {"k1": 1.0, "k2": 100.0, "D": 1.5}


def test_switching_k1_wins_over_its_stage_b_ka():
    params = get_controller("switching").params()
    gains, missing = field_gains(params)
    assert gains == {"k1": params.k1, "k2": params.k2, "D": params.D} and missing == ()


@pytest.mark.parametrize("kind", ["pfm", "switching", "tracking", "polar", "time_varying"])
def test_analysis_basin_and_overlay_agree(kind):
    params = _params(kind)
    setup = point_mass_setup(
        [(1.0, 1.0)], (9.0, 9.0), [Circle((5.0, 5.0), 1.0)], bounds=((0, 0), (10, 10))
    )
    robot = replace(setup.robots[0], controller_params=params)
    field, missing = field_for_robot(setup, robot)
    want, want_missing = field_gains(params)
    assert (field.k1, field.k2, field.D) == (want["k1"], want["k2"], want["D"])
    assert missing == want_missing
    fp = compute_field(field, resolution=20).field  # the browser's overlay samples it as is
    assert (fp.k1, fp.k2, fp.D, fp.radius) == (field.k1, field.k2, field.D, field.radius)
    inputs = ConditionInputs(
        controller=kind,
        gains=params.model_dump(),
        model_kind="double_integrator",
        model={"radius": 0.5},
        shapes=field.shapes,
        bounds=field.bounds,
        goal=field.goal,
        start=np.array([1.0, 1.0]),
    )
    f = inputs.field
    assert (f.k1, f.k2, f.D, f.radius) == (field.k1, field.k2, field.D, field.radius)
