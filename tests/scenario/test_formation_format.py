"""The scenario's top-level ``formation`` block (Ch. 6): accepted, and refused with
its JSON path and exit code 2 when it names unknown robots, is not sequentially
complete, or has a Kc that is not row stochastic."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from sandbox.cli.main import main
from sandbox.core.controllers.formation.graph import edges_at, never_connected, switch_index
from sandbox.core.controllers.formation.params import FormationParams
from sandbox.scenario import load_scenario
from sandbox.sim.setup import setup_from_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
B = SCENARIOS / "ch6_fig6_6_formation.json"


def _doc() -> dict[str, Any]:
    return json.loads(B.read_text())  # type: ignore[no-any-return]


def _validate(tmp_path: Path, doc: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> str:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    assert main(["validate", str(path)]) == 2
    return capsys.readouterr().err


def test_the_block_reaches_every_agent_and_only_them() -> None:
    setup = setup_from_scenario(load_scenario(B))
    teams = [r.controller_params.team for r in setup.robots]  # type: ignore[attr-defined]
    assert all(t is teams[0] and t is not None for t in teams)
    assert dict(teams[0].offsets) == {"a1": (0, 40), "a2": (80, -40), "a3": (-80, -40)}
    # Equal parameters: the team is one batch.
    from sandbox.sim.engine import Simulation

    assert len(Simulation(setup, record=False).groups) == 1


def test_a_scenario_without_the_block_is_unchanged() -> None:
    doc = load_scenario(SCENARIOS / "ch6_fig6_5_single.json")
    assert doc.formation is None and "formation" not in doc.to_json_data()
    again = load_scenario(B)
    assert again.to_json_data()["formation"]["leader"] == "leader"


def test_offsets_for_an_unknown_robot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = _doc()
    doc["formation"]["offsets"]["ghost"] = [0, 200]
    err = _validate(tmp_path, doc, capsys)
    assert "formation.offsets.ghost" in err and "no robot 'ghost'" in err


def test_a_schedule_that_never_connects_an_agent(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = _doc()
    doc["formation"]["schedule"] = {
        "kind": "timed",
        "graphs": [
            {"t": 0, "edges": [["a1", "leader"], ["a1", "a2"], ["a1", "a3"]]},
            {"t": 100, "edges": [["a1", "leader"], ["a1", "a2"]]},
        ],
    }
    err = _validate(tmp_path, doc, capsys)
    assert "formation.schedule" in err and "not sequentially complete" in err and "'a3'" in err
    # The same graphs repeated every 200 s are sequentially complete.
    doc["formation"]["schedule"]["period"] = 200.0
    path = tmp_path / "ok.json"
    path.write_text(json.dumps(doc))
    assert main(["validate", str(path)]) == 0


def test_a_kc_that_is_not_row_stochastic(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = _doc()
    doc["formation"]["Kc"] = [[0.5, 0.5], [0.2, 0.7]]
    err = _validate(tmp_path, doc, capsys)
    assert "formation.Kc[1]" in err and "not row stochastic" in err
    doc["formation"]["Kc"] = [[1.0, 0.0, 0.0], [0, 1, 0], [0, 0, 1]]
    assert "formation.Kc" in _validate(tmp_path, doc, capsys)


@pytest.mark.parametrize(
    "change, path",
    [
        (lambda d: d["formation"].update(leader="nobody"), "formation.leader"),
        (lambda d: d["robots"][1].update(target="elsewhere"), "robots[1].target"),
        (
            lambda d: d["formation"]["schedule"]["graphs"][0].append(["a1", "zz"]),
            "formation.schedule.graphs[0][3][1]",
        ),
        (lambda d: d["formation"]["offsets"].update(a2=[20, 40]), "formation.offsets.a2"),
        (
            lambda d: d["robots"][0]["controller"].update(team=copy.deepcopy(d["formation"])),
            "robots[0].controller.team",
        ),
    ],
)
def test_other_faults_name_their_path(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: Any, path: str
) -> None:
    doc = _doc()
    change(doc)
    assert path in _validate(tmp_path, doc, capsys)


def test_schedules_are_functions_of_time() -> None:
    team = load_scenario(B).formation
    assert team is not None and team.schedule.kind == "random"
    ks = [switch_index(team, t) for t in (0.0, 59.9, 60.0, 125.0)]
    assert ks == [0, 0, 1, 2]
    assert edges_at(team, 61.0) == edges_at(team, 119.0)
    assert never_connected(team) == ()
    drawn = {edges_at(team, 60.0 * k) for k in range(40)}
    assert len(drawn) == len(team.schedule.graphs)  # type: ignore[union-attr]


def test_critical_damping_is_the_default() -> None:
    p = FormationParams()
    assert p.xi == pytest.approx(2.0 * p.ka**0.5)
