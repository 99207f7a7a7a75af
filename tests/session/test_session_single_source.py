"""The scenario document is a tab's single source of truth (headless, no browser).

A gain, a controller, a drag's end and *Theorem gains* are document edits, validated
once; the running setup is the one derived from the document (never copied back into
it); commands dispatch through type → handler tables.
"""

from __future__ import annotations

import copy
import inspect
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sandbox.scenario import validate_scenario
from sandbox.session import authoring as a
from sandbox.session import commands as c
from sandbox.session import document as document_module
from sandbox.session import edit_commands as e
from sandbox.session import state as state_module
from sandbox.session.document import Document
from sandbox.session.loader import catalog
from sandbox.session.state import SessionState
from sandbox.sim.engine import Setup
from sandbox.sim.setup import setup_from_scenario
from sandbox.ui import tab as tab_module

ROOT = Path(__file__).resolve().parents[2]
ESCAPE = ROOT / "scenarios" / "ch2_escape_2d.json"  # three switching robots, nine obstacles
DETOUR = ROOT / "scenarios" / "ch5_fig5_5_detour.json"  # one polar unicycle


def state(path: Path = ESCAPE, workdir: Path | None = None) -> SessionState:
    return SessionState(catalog(workdir=workdir), path, workdir=workdir)


def summary(setup: Setup) -> dict[str, Any]:
    """What a setup is made of, comparable with ``==``."""
    world = setup.world
    return {
        "obstacles": [np.asarray(o.shape.reference).round(9).tolist() for o in world.obstacles],
        "targets": {k: np.asarray(t.position).tolist() for k, t in world.targets.items()},
        "robots": [
            (
                r.id,
                r.model.kind,
                r.controller.kind,
                r.controller_params.model_dump(mode="json"),
                np.asarray(r.x0).tolist(),
            )
            for r in setup.robots
        ],
    }


def derived(s: SessionState) -> Setup:
    """The setup built afresh from the tab's document."""
    assert s.document.data is not None
    return setup_from_scenario(validate_scenario(copy.deepcopy(s.document.data)))


class Counting:
    """Counts the calls of a function it stands in for."""

    def __init__(self, real: Any) -> None:
        self.real, self.calls = real, 0

    def __call__(self, *args: Any, **kw: Any) -> Any:
        self.calls += 1
        return self.real(*args, **kw)


@pytest.fixture
def counts(monkeypatch: pytest.MonkeyPatch) -> tuple[Counting, Counting]:
    """``(validations, derivations)`` of the document (loading one validates it: set
    ``calls = 0`` after)."""
    validate = Counting(document_module.validate_scenario)
    derive = Counting(document_module.setup_from_scenario)
    monkeypatch.setattr(document_module, "validate_scenario", validate)
    monkeypatch.setattr(document_module, "setup_from_scenario", derive)
    return validate, derive


def test_a_gain_is_one_document_edit_and_the_setup_is_derived_from_the_document(counts):
    validate, derive = counts
    s = state()
    validate.calls = derive.calls = 0
    before = s.document.data
    s.apply(c.Play())
    s.advance(0.1, budget=10.0)
    t = s.sim.t
    s.apply(c.SetGain("ka", 7.0))  # a gain the memory does not hold: the run goes on
    # The document changed by exactly the gain, on every robot with the controller.
    assert s.document.data == a.set_gains(before, [0, 1, 2], {"ka": 7.0})
    assert [r["controller"] for r in s.document.data["robots"]] == [
        {"kind": "switching", "ka": 7.0}
    ] * 3
    assert before["robots"][0]["controller"] == {"kind": "switching"}  # never changed in place
    assert s.document.data["obstacles"] is before["obstacles"]  # what is not edited is shared
    # Validated once, derived once; the run goes on in the derived setup.
    assert (validate.calls, derive.calls) == (1, 1)
    assert s.setup is s.document.setup and s.sim.setup is s.setup
    assert summary(s.setup) == summary(derived(s))
    assert [r.controller_params.ka for r in s.setup.robots] == [7.0] * 3
    assert s.sim.t == t
    # A run of edits of one gain is one undo step; undo derives the setup again.
    s.apply(c.SetGain("ka", 8.0))
    assert len(s.document.history) == 1 and (validate.calls, derive.calls) == (2, 2)
    s.apply(e.Undo())
    assert s.document.data == before and s.setup is s.document.setup
    assert [r.controller_params.ka for r in s.setup.robots] == [6.0] * 3


def test_a_refused_gain_is_worded_with_its_bounds_and_changes_nothing(counts):
    validate, derive = counts
    s = state()
    validate.calls = derive.calls = 0
    before, setup, rev = s.document.data, s.setup, s.gains_rev
    s.apply(c.SetGain("k2", -1.0))
    notice = s.notices[-1]
    assert notice.title == "Gain refused" and notice.color == "yellow"
    assert notice.body == (
        "k2 = -1 refused: k2 must be in (0, 10000] — Repulsive gain k2 of the log barrier (2.1.5)."
    )
    assert s.document.faults == [  # the document's own, every robot with the controller
        f"robots[{i}].controller.k2: must be > 0" for i in range(3)
    ]
    assert s.document.data is before and s.setup is setup and s.gains_rev == rev + 1
    assert (validate.calls, derive.calls) == (1, 0)
    s.apply(c.SetGain("xi", 0.5))  # a rule between gains: ξ > γ
    assert s.notices[-1].body == (
        "xi (ξ) = 0.5 refused: xi (0.5) must exceed gamma (1.0): (2.3.3) needs ξ(·) > γ"
    )
    s.apply(c.SetGain("nope", 1.0))
    assert s.notices[-1].body == "this controller has no gain 'nope'"
    s.apply(c.SetGain("k2", 100.0))  # the value in force: no edit, nothing validated
    assert not s.document.history.can_undo and validate.calls == 3


def test_a_drag_previews_without_the_document_and_its_end_is_the_edit(counts):
    validate, derive = counts
    s = state()
    validate.calls = derive.calls = 0
    before = s.document.data
    center = before["obstacles"][2]["center"]  # twin_n at (15.848, 35.016)
    for k in range(1, 6):
        s.apply(c.MoveObstacle(2, (15.0 + k, 20.0)))  # mid-drag: the running world only
    assert np.allclose(s.setup.world.obstacles[2].shape.reference, (20.0, 20.0))
    assert s.document.data is before and validate.calls == 0 and derive.calls == 0
    assert s.setup is not s.document.setup  # a preview
    # An edit of something else derives the setup from the document: the preview is not
    # copied into it (the old path synced the whole setup back), it is dropped.
    s.apply(c.SetGain("k1", 2.0))
    assert s.document.data["obstacles"][2]["center"] == center
    assert np.allclose(s.setup.world.obstacles[2].shape.reference, center)
    assert s.setup is s.document.setup
    # The end of a drag is one edit, measured from the document's placement.
    s.apply(c.MoveObstacle(2, (12.0, 21.0)))
    s.apply(c.MoveObstacle(2, (12.5, 21.5), final=True))
    assert s.document.data["obstacles"][2]["center"] == [12.5, 21.5]
    assert s.document.history.undo_label() == "move obstacle twin_n (circle)"
    assert s.setup is s.document.setup and summary(s.setup) == summary(derived(s))
    assert (validate.calls, derive.calls) == (2, 2)


def test_a_robot_start_and_a_target_dragged_end_in_the_document():
    s = state()
    s.apply(c.MoveRobotStart(0, (2.0, 2.0)))
    assert s.document.data["robots"][0]["start"]["position"] == [1, 1]  # preview only
    assert np.allclose(s.sim.positions()[0], (2.0, 2.0)) and s.sim.t == 0.0
    s.apply(c.MoveRobotStart(0, (2.5, 1.5), final=True))
    assert s.document.data["robots"][0]["start"] == {"position": [2.5, 1.5], "velocity": [0, 0]}
    assert np.allclose(s.sim.positions()[0], (2.5, 1.5)) and s.setup is s.document.setup
    s.apply(c.MoveTarget("goal", (27.0, 27.0), final=True))
    assert s.document.data["targets"] == [{"id": "goal", "position": [27.0, 27.0]}]
    assert np.allclose(s.setup.world.targets["goal"].position, (27.0, 27.0))
    s.apply(c.MoveRobotStart(1, (15.0, 34.0)))  # onto obstacle twin_n: fine mid-drag
    assert np.allclose(s.sim.positions()[1], (15.0, 34.0))
    s.apply(c.MoveRobotStart(1, (15.0, 35.0), final=True))  # refused: snaps back
    assert s.notices[-1].body.startswith(
        "robots[1].start.position: robot r2 starts inside or touching obstacle twin_n"
    )
    assert s.document.data["robots"][1]["start"]["position"] == [25, 5]
    assert np.allclose(s.sim.positions()[1], (25.0, 5.0)) and s.sim.t == 0.0
    assert s.setup is s.document.setup and summary(s.setup) == summary(derived(s))


def test_controller_switch_and_refusal_are_document_edits():
    s = state()
    before, rev = s.document.data, s.controller_rev
    s.apply(c.SetController("polar"))  # it drives unicycles, not point masses
    notice = s.notices[-1]
    assert notice.title == "Cannot use Polar-coordinate unicycle law with saturation (5.3.1/5.3.16)"
    assert notice.body.startswith("robots[0].controller.kind: ")
    assert s.document.data is before and s.controller_kind() == "switching"
    assert s.controller_rev == rev + 1  # the dropdown snaps back
    s.apply(c.SetGain("k2", 150.0))
    s.apply(c.SetController("pfm"))
    assert [r["controller"] for r in s.document.data["robots"]] == [{"kind": "pfm"}] * 3
    assert s.setup is s.document.setup and s.controller_kind() == "pfm"
    s.apply(c.SetController("switching"))  # back to the gains as loaded: the defaults
    assert [r["controller"] for r in s.document.data["robots"]] == [{"kind": "switching"}] * 3
    s.apply(c.SetGain("k2", 150.0))
    s.apply(c.ResetGains())
    assert s.document.data == before and s.setup.robots[2].controller_params.k2 == 100.0


def test_theorem_gains_are_written_into_the_document(tmp_path: Path):
    s = state(DETOUR, workdir=tmp_path)
    s.apply(c.TheoremGains())
    ctrl = s.document.data["robots"][0]["controller"]
    # (5.3.22) with v̄r = 0.2 m/s, ω̄r = 6 rad/s, voi = 0: ko = ω̄r/2π, Do = (2 + 2π ln 3)·v̄r/ω̄r.
    assert ctrl["ko"] == pytest.approx(6.0 / (2 * math.pi))
    assert ctrl["Do"] == pytest.approx((2 + 2 * math.pi * math.log(3)) * 0.2 / 6.0)
    assert ctrl["k"] == pytest.approx(3 * math.pi) and ctrl["D"] == 0.1  # not designed
    assert s.notices[-1].title == "Theorem gains"
    assert "ko = 0.9549, Do = 0.2968" in s.notices[-1].body
    assert s.setup is s.document.setup and summary(s.setup) == summary(derived(s))
    s.apply(e.Save("designed"))
    saved = json.loads((tmp_path / "designed.json").read_text())
    assert saved["robots"][0]["controller"]["ko"] == pytest.approx(0.95493, abs=1e-5)


def test_every_command_has_one_handler_in_a_table():
    kinds = [getattr(c, n) for n in c.__all__] + [getattr(e, n) for n in e.__all__]
    concrete = [
        k for k in kinds
        if inspect.isclass(k) and issubclass(k, c.Command) and not k.__subclasses__()
    ]  # fmt: skip
    assert len(concrete) == 23 + 19
    for kind in concrete:
        mro = kind.__mro__
        in_tab = any(k in tab_module._OWN for k in mro)
        in_state = any(k in state_module._HANDLERS for k in mro)
        assert in_tab or in_state, kind
        if not in_tab and issubclass(kind, e.EditCommand) and kind not in (e.Save, e.Upload):
            assert kind in document_module._HANDLERS, kind
    # No isinstance chain is left in the appliers.
    for source in (SessionState.apply, Document.apply, tab_module.Session._apply):
        assert "isinstance" not in inspect.getsource(source)
