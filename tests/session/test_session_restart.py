"""A change of law restarts the run at t = 0 from the start state (headless).

Another controller, or a gain its law's memory holds (the params model's
``memory_gains``), cannot go on from where the run stands: the robots go back to their
starts and the clock to 0, with a notice.  A gain the memory does not hold continues
from here; after the run's time is up it stays finished and Play starts it again.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from sandbox.core.controllers import CONTROLLERS
from sandbox.core.controllers.pfm.controller import PfmParams
from sandbox.core.controllers.registry import memory_gains
from sandbox.core.controllers.switching.params import SwitchingParams
from sandbox.core.controllers.time_varying.params import TimeVaryingParams
from sandbox.core.geometry import Circle
from sandbox.session import commands as c
from sandbox.session import edit_commands as e
from sandbox.session.live_edits import restart_reason, set_params
from sandbox.session.loader import catalog, from_setup
from sandbox.session.state import SessionState
from tests.engine_util import point_mass_setup

ROOT = Path(__file__).resolve().parents[2]
ESCAPE = ROOT / "scenarios" / "ch2_escape_2d.json"  # the default: three switching robots
RESTARTED = "Restarted at t = 0"


def escape() -> SessionState:
    return SessionState(catalog(), ESCAPE)


def short_run(duration: float = 2.0) -> SessionState:
    """One pfm point mass (a setup built in code: no document) run to its end."""
    setup = point_mass_setup([(2.0, 3.0)], (18.0, 13.5), [Circle((10.0, 8.5), 2.5)],
                             duration=duration)  # fmt: skip
    s = SessionState([], from_setup(setup, title="short"))
    s.apply(c.SetSpeed(10.0))
    s.apply(c.Play())
    for _ in range(400):
        if s.finished:
            break
        s.advance(0.1, budget=10.0)
    assert s.finished and s.sim.t >= duration - 1e-9  # time up
    return s


def starts(s: SessionState) -> np.ndarray:
    return np.array([r.x0[: s.dim] for r in s.setup.robots])


def restarts(s: SessionState) -> list[str]:
    return [n.body for n in s.notices if n.title == RESTARTED]


def test_a_controller_change_after_a_run_restarts_at_t0_from_the_start_state():
    s = escape()
    s.apply(c.SetController("pfm"))
    assert restarts(s) == []  # nothing had run: nothing to say
    s.apply(c.Step(count=300))
    assert s.sim.t == pytest.approx(3.0) and s.sim.steps == 300
    assert np.linalg.norm(s.sim.positions() - starts(s), axis=1).min() > 0.1
    rev = s.reset_rev
    s.apply(c.SetController("time_varying"))
    assert s.controller_kind() == "time_varying"
    assert s.sim.t == 0.0 and s.sim.steps == 0 and not s.finished
    np.testing.assert_array_equal(s.sim.positions(), starts(s))
    np.testing.assert_array_equal(s.sim.velocities(), np.zeros((3, 2)))
    assert s.reset_rev == rev + 1  # trails and plots cleared
    assert [len(p.columns()[0]) for p in s.plots] == [1, 1, 1]  # only the t = 0 sample
    assert restarts(s) == ["restarted at t = 0: the controller changed from pfm to time_varying"]
    # Undoing it is a change of law too.
    s.apply(c.Step(count=50))
    s.apply(e.Undo())
    assert s.controller_kind() == "pfm" and s.sim.t == 0.0
    np.testing.assert_array_equal(s.sim.positions(), starts(s))
    assert len(restarts(s)) == 2


def test_after_the_end_a_controller_change_plays_from_t0_not_for_one_step():
    s = short_run()
    s.apply(c.SetController("time_varying"))
    assert s.sim.t == 0.0 and not s.finished and not s.playing
    np.testing.assert_array_equal(s.sim.positions(), starts(s))
    assert restarts(s) == ["restarted at t = 0: the controller changed from pfm to time_varying"]
    s.apply(c.SetSpeed(1.0))
    s.apply(c.Play())
    for _ in range(5):
        s.advance(0.1, budget=10.0)
    assert s.sim.t == pytest.approx(0.5) and s.playing and not s.finished


def test_a_gain_the_memory_holds_restarts_and_one_it_does_not_continues():
    s = escape()  # switching: its stage-B memory holds k1, k2, D and the direction
    s.apply(c.Step(count=200))
    t, pos = s.sim.t, s.sim.positions()
    s.apply(c.SetGain("ka", 7.0))  # the planned goal's tracking gain: not in memory
    assert s.sim.t == t == pytest.approx(2.0) and s.sim.steps == 200
    np.testing.assert_array_equal(s.sim.positions(), pos)
    assert [r.controller_params.ka for r in s.setup.robots] == [7.0] * 3
    assert restarts(s) == []
    s.apply(c.Step(count=10))
    s.apply(c.SetGain("k2", 120.0))
    assert [r.controller_params.k2 for r in s.setup.robots] == [120.0] * 3
    assert s.sim.t == 0.0 and s.sim.steps == 0
    np.testing.assert_array_equal(s.sim.positions(), starts(s))
    assert restarts(s) == ["restarted at t = 0: k2 changed, which switching's memory holds"]
    assert s.document.data["robots"][0]["controller"] == {"kind": "switching", "ka": 7.0,
                                                           "k2": 120.0}  # fmt: skip


def test_several_gains_at_once_restart_only_if_the_memory_holds_one():
    s = escape()
    s.apply(c.SetGain("ka", 7.0))
    s.apply(c.Step(count=100))
    s.apply(c.ResetGains())  # back to ka = 6: memory-free, the run goes on
    assert s.setup.robots[0].controller_params.ka == 6.0
    assert s.sim.t == pytest.approx(1.0) and restarts(s) == []
    s.apply(c.SetGain("D", 2.0))  # the memory holds D: a restart
    assert s.sim.t == 0.0
    s.apply(c.Step(count=100))
    s.apply(c.ResetGains())  # and back to D = 1.5: another
    assert s.setup.robots[0].controller_params.D == 1.5 and s.sim.t == 0.0
    # Both said so; the same notice repeated within 2 s is shown once (notify).
    assert restarts(s) == ["restarted at t = 0: D changed, which switching's memory holds"]


def test_after_the_end_a_memory_free_gain_stays_finished_and_play_starts_again():
    s = short_run()  # pfm: memoryless, every gain continues
    end = s.sim.t
    s.apply(c.SetGain("xi", 4.0))
    assert s.setup.robots[0].controller_params.xi == 4.0
    assert s.sim.t == end and s.finished and restarts(s) == []
    s.apply(c.Play())  # a finished run starts again at t = 0 (before: 0.02 s, "finished")
    assert s.sim.t == 0.0 and s.playing
    s.apply(c.SetSpeed(1.0))
    for _ in range(5):
        s.advance(0.1, budget=10.0)
    assert s.sim.t == pytest.approx(0.5) and not s.finished


def test_a_moved_goal_after_every_robot_rested_goes_on():
    setup = point_mass_setup([(2.0, 2.0)], (3.0, 2.0), [], duration=60.0)
    s = SessionState([], from_setup(setup))
    s.apply(c.SetSpeed(20.0))
    s.apply(c.Play())
    for _ in range(200):
        if s.finished:
            break
        s.advance(0.1, budget=10.0)
    assert s.finished and s.sim.t < 60.0  # every robot at rest on its goal
    t = s.sim.t
    s.apply(c.MoveTarget(s.setup.robots[0].target, (8.0, 2.0)))
    assert not s.finished and s.sim.t == t and restarts(s) == []


def test_every_params_model_declares_the_gains_its_memory_holds():
    for spec in CONTROLLERS.values():
        assert "memory_gains" in vars(spec.params), spec.kind  # on the model itself
        assert memory_gains(spec.params) <= set(spec.params.model_fields), spec.kind
    assert memory_gains(PfmParams) == frozenset()  # (2.1.6) is memoryless
    assert memory_gains(SwitchingParams) == {"k1", "k2", "D", "direction"}
    assert {"ka", "D", "rf", "lambda1"} <= memory_gains(TimeVaryingParams)
    assert not {"kr", "k", "vd_max"} & memory_gains(TimeVaryingParams)
    assert "memory_gains" not in SwitchingParams.model_fields  # a declaration, not a gain
    assert "memory_gains" not in SwitchingParams().model_dump()

    class Undeclared(PfmParams):
        memory_gains: ClassVar[frozenset[str]] = None  # type: ignore[assignment]

    assert memory_gains(Undeclared) == set(PfmParams.model_fields)  # the safe reading

    class Wrong(PfmParams):
        memory_gains: ClassVar[frozenset[str]] = frozenset({"k9"})

    with pytest.raises(ValueError, match="declares memory gains it does not have: k9"):
        replace(CONTROLLERS["pfm"], params=Wrong)


def test_restart_reason_names_the_first_change_of_law():
    s = escape()
    setup = s.setup
    assert restart_reason(setup, setup) is None
    ka = set_params(setup, 0, SwitchingParams(ka=7.0))
    assert restart_reason(setup, ka) is None
    both = set_params(setup, 0, SwitchingParams(k1=2.0, direction="cw", ka=7.0))
    assert restart_reason(setup, both) == "direction, k1 changed, which switching's memory holds"
    pfm = replace(setup, robots=tuple(replace(r, controller=CONTROLLERS["pfm"],
                                              controller_params=PfmParams())
                                      for r in setup.robots))  # fmt: skip
    assert restart_reason(setup, pfm) == "the controller changed from switching to pfm"
