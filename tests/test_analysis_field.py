"""``field_gains``: one rule for the gains of the field, used by analyze, basin maps and UI."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pydantic import BaseModel

from sandbox.core.analysis.conditions import ConditionInputs
from sandbox.core.analysis.field import (
    FIELD_DEFAULTS,
    field_gain_sources,
    field_gains,
)
from sandbox.core.controllers import get_controller
from sandbox.core.geometry import Circle
from sandbox.sim.batch import PFM_DEFAULTS, field_for_robot
from sandbox.ui.overlays import field_params
from tests.engine_util import point_mass_setup


class Ch2(BaseModel):
    k1: float = 2.0
    k2: float = 50.0
    D: float = 3.0


class Ch4(BaseModel):
    ka: float = 4.0
    kr: float = 7.0
    D: float = 1.0


class Ch5(BaseModel):
    k: float = 9.0
    ko: float = 3.0
    Do: float = 0.5


class Bad(BaseModel):
    k1: float = float("nan")
    k2: float = -1.0
    D: float = 0.0


@pytest.mark.parametrize(
    ("params", "gains", "defaulted", "sources"),
    [
        (Ch2(), {"k1": 2.0, "k2": 50.0, "D": 3.0}, (), {"k1": "k1", "k2": "k2", "D": "D"}),
        (Ch4(), {"k1": 2.0, "k2": 7.0, "D": 1.0}, (), {"k1": "ka/2", "k2": "kr", "D": "D"}),
        # Ch. 5's ko steers and its D is a stop distance: the field uses Do, default k2.
        (Ch5(), {"k1": 1.0, "k2": 100.0, "D": 0.5}, ("k1", "k2"), {"k1": "default", "D": "Do"}),
        (Bad(), FIELD_DEFAULTS, ("k1", "k2", "D"), {"k1": "default", "k2": "default"}),
        (object(), FIELD_DEFAULTS, ("k1", "k2", "D"), {"D": "default"}),
        ({"ka": 6.0, "Di": 2.0}, {"k1": 3.0, "k2": 100.0, "D": 2.0}, ("k2",), {"D": "Di"}),
    ],
    ids=["k1-k2-D", "ka-kr", "polar", "invalid", "none", "mapping"],
)
def test_the_rule(params, gains, defaulted, sources):
    got, missing = field_gains(params)
    assert got == gains and missing == defaulted
    assert sources.items() <= field_gain_sources(params).items()
    assert PFM_DEFAULTS == FIELD_DEFAULTS == {"k1": 1.0, "k2": 100.0, "D": 1.5}


def test_switching_k1_wins_over_its_stage_b_ka():
    params = get_controller("switching").params()
    gains, missing = field_gains(params)
    assert gains == {"k1": params.k1, "k2": params.k2, "D": params.D} and missing == ()


@pytest.mark.parametrize("params", [Ch2(), Ch4(), Ch5(), Bad()], ids=["ch2", "ch4", "ch5", "bad"])
def test_analysis_basin_and_overlay_agree(params):
    setup = point_mass_setup(
        [(1.0, 1.0)], (9.0, 9.0), [Circle((5.0, 5.0), 1.0)], bounds=((0, 0), (10, 10))
    )
    robot = replace(setup.robots[0], controller_params=params)
    field, missing = field_for_robot(setup, robot)
    want, want_missing = field_gains(params)
    assert (field.k1, field.k2, field.D) == (want["k1"], want["k2"], want["D"])
    assert missing == want_missing
    fp = field_params(params, 0.5, np.array([9.0, 9.0]))
    assert (fp.k_att, fp.k_rep, fp.D) == (field.k1, field.k2, field.D)
    inputs = ConditionInputs(
        controller="x",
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
