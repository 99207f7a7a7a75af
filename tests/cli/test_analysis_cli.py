"""``reactive-sandbox analyze`` and ``basin``: the public JSON contract and exit codes."""

from __future__ import annotations

import copy
import json
import struct
from pathlib import Path

import pytest

from sandbox.cli.main import main

EXAMPLE = {
    "version": 1,
    "name": "ch2-example1",
    "dimension": 2,
    "bounds": {"min": [-30, -30], "max": [30, 40]},
    "obstacles": [{"id": "c1", "shape": "circle", "center": [0, 18], "radius": 3}],
    "targets": [{"id": "goal", "position": [0, 0]}],
    "robots": [
        {
            "id": "r1",
            "model": {
                "kind": "double_integrator",
                "radius": 0,
                "sensor_range": 2.0,
                "max_speed": 2.0,
            },
            "start": {"position": [0, 35]},
            "target": "goal",
            "controller": {"kind": "pfm", "k1": 1, "k2": 100, "D": 10},
        }
    ],
    "sim": {"dt": 0.01, "duration": 30, "goal_tolerance": 0.1},
}


def write(tmp_path: Path, doc: dict, name: str = "s.json") -> str:
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return str(p)


def example2() -> dict:
    doc = copy.deepcopy(EXAMPLE)
    doc["name"] = "ch2-example2"
    doc["obstacles"] = [{"id": "b1", "shape": "rectangle", "center": [0, 18], "size": [8, 6]}]
    return doc


def test_analyze_json_contract_example_1(tmp_path, capsys):
    assert main(["analyze", write(tmp_path, EXAMPLE), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"scenario", "stationary_points", "centripetal_threshold", "conditions"} <= set(doc)
    assert doc["scenario"] == "ch2-example1"
    (p,) = doc["stationary_points"]
    assert {"position", "kind", "eigenvalues", "potential", "kaq", "krq", "curvature_test"} <= set(
        p
    )
    assert p["kind"] == "saddle" and p["curvature_test"] == "saddle"
    assert p["position"] == pytest.approx([0.0, 22.7986], abs=5e-5)
    assert p["eigenvalues"] == pytest.approx([7.5025, -32.9123], rel=2e-4)
    assert p["kaq"] == pytest.approx(0.0439, rel=2e-3) and p["krq"] == pytest.approx(
        0.2084, rel=2e-3
    )
    assert p["eigenvalues"][0] >= p["eigenvalues"][1]
    assert doc["centripetal_threshold"] is None
    ids = [c["id"] for c in doc["conditions"]]
    assert "remark-2.2.1" in ids
    for c in doc["conditions"]:
        assert {"id", "statement", "holds", "detail"} <= set(c) and isinstance(c["holds"], bool)
    assert next(c for c in doc["conditions"] if c["id"] == "remark-2.2.1")["holds"] is True


def test_analyze_example_2_has_a_local_minimum(tmp_path, capsys):
    assert main(["analyze", write(tmp_path, example2()), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    minima = [p for p in doc["stationary_points"] if p["kind"] == "local_minimum"]
    assert len(minima) == 1
    m = minima[0]
    assert m["eigenvalues"] == pytest.approx([-2.0, -32.9123], rel=2e-4)
    assert m["krq"] == pytest.approx(0.0, abs=1e-12) and m["curvature_test"] == "local_minimum"
    assert doc["centripetal_threshold"] == pytest.approx(m["potential"])
    assert 0.0 < doc["region_of_attraction"]["fraction_of_free_space"] < 1.0
    assert next(c for c in doc["conditions"] if c["id"] == "remark-2.2.1")["holds"] is False


def test_analyze_reports_no_region_when_the_goal_is_repelled(tmp_path, capsys):
    """D = 20 on round_obstacle: the goal lies in the repelling region (Lemma 2.3.3)."""
    doc = json.loads(
        (Path(__file__).resolve().parents[2] / "scenarios" / "round_obstacle.json").read_text()
    )
    doc.pop("$schema", None)
    doc["robots"][0]["controller"]["D"] = 20.0
    path = write(tmp_path, doc)
    assert main(["analyze", path, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["goal_is_global_minimum"] is False
    assert out["region_of_attraction"] is None
    reason = out["region_of_attraction_reason"]
    assert "repelling region" in reason and "c1" in reason
    assert {"scenario", "stationary_points", "centripetal_threshold", "conditions"} <= set(out)
    assert main(["analyze", path]) == 0
    text = capsys.readouterr().out
    assert "Region of attraction: none" in text and "all collision-free" not in text
    # The default D = 1.5 keeps the goal clear: the region is reported, no reason.
    doc["robots"][0]["controller"]["D"] = 1.5
    assert main(["analyze", write(tmp_path, doc, "ok.json"), "--json"]) == 0
    ok = json.loads(capsys.readouterr().out)
    assert ok["region_of_attraction"]["fraction_of_free_space"] == 1.0
    assert ok["region_of_attraction_reason"] is None


def test_analyze_text_output(tmp_path, capsys):
    assert main(["analyze", write(tmp_path, example2())]) == 0
    out = capsys.readouterr().out
    assert "local_minimum" in out and "Centripetal threshold Pc =" in out and "Conditions:" in out


def test_analyze_picks_the_robot_and_its_gains(tmp_path, capsys):
    doc = copy.deepcopy(EXAMPLE)
    second = copy.deepcopy(doc["robots"][0])
    second["id"] = "r2"
    second["model"]["radius"] = 0.5
    second["controller"] = {"kind": "pfm", "k1": 1, "k2": 100, "D": 5}
    doc["robots"].append(second)
    path = write(tmp_path, doc)
    assert main(["analyze", path, "--robot", "r2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "r2" and out["field"]["D"] == 5 and out["field"]["radius"] == 0.5
    (p,) = out["stationary_points"]
    assert p["position"][1] != pytest.approx(22.7986, abs=1e-3)  # another field
    assert main(["analyze", path, "--robot", "nobody"]) == 2
    assert "nobody" in capsys.readouterr().err


def test_analyze_bad_scenario_exits_2(tmp_path, capsys):
    doc = copy.deepcopy(EXAMPLE)
    doc["version"] = 7
    assert main(["analyze", write(tmp_path, doc)]) == 2
    assert main(["analyze", str(tmp_path / "missing.json")]) == 2


def test_analyze_switching_lists_its_conditions(tmp_path, capsys):
    doc = copy.deepcopy(EXAMPLE)
    doc["robots"][0]["controller"] = {"kind": "switching"}
    doc["robots"][0]["model"]["max_accel"] = 30.0
    assert main(["analyze", write(tmp_path, doc), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    by_id = {c["id"]: c for c in out["conditions"]}
    assert {"lemma-2.3.1-1", "lemma-2.3.1-2", "remark-2.3.2-3", "eq-2.3.4", "lemma-2.3.2"} <= set(
        by_id
    )
    assert by_id["lemma-2.3.1-1"]["holds"] is True  # (6 + 3.16)·2 = 18.3 < 30
    assert by_id["eq-2.3.4"]["holds"] is False  # default δ = 1.5 is above the bound
    assert out["field"]["D"] == 1.5  # switching's own default D


U_SCENARIO = {
    "version": 1,
    "name": "u-trap",
    "dimension": 2,
    "bounds": {"min": [0, 0], "max": [12, 12]},
    "obstacles": [
        {
            "id": "u",
            "shape": "polygon",
            "vertices": [[3, 8], [9, 8], [9, 4], [8, 4], [8, 7], [4, 7], [4, 4], [3, 4]],
        }
    ],
    "targets": [{"id": "goal", "position": [6, 11]}],
    "robots": [
        {
            "id": "r1",
            "model": {"kind": "double_integrator", "radius": 0.5, "max_speed": 2.0},
            "start": {"position": [6, 1]},
            "target": "goal",
            "controller": {"kind": "pfm"},
        }
    ],
    "sim": {"dt": 0.02, "duration": 20, "goal_tolerance": 0.1},
}


def test_basin_json(tmp_path, capsys):
    out = tmp_path / "basin.json"
    assert main(["basin", write(tmp_path, U_SCENARIO), "--grid", "6", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["controller"] == "pfm" and len(doc["labels"]) == 6
    assert sum(doc["counts"].values()) == 36
    assert doc["counts"]["trapped"] > 0 and doc["counts"]["reached"] > 0
    assert str(out) in capsys.readouterr().out


def test_basin_png(tmp_path):
    out = tmp_path / "basin.png"
    assert (
        main(
            [
                "basin",
                write(tmp_path, U_SCENARIO),
                "--grid",
                "5",
                "--duration",
                "5",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    assert w >= 500 and h > w  # the map (5 blocks of 102 px) plus the legend


def test_png_without_pillow_is_valid(tmp_path):
    import zlib

    import numpy as np

    from sandbox.cli.basin import _png_bytes

    rgb = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    data = _png_bytes(rgb)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    idat = data.index(b"IDAT")
    n = struct.unpack(">I", data[idat - 4 : idat])[0]
    raw = zlib.decompress(data[idat + 4 : idat + 4 + n])
    assert raw == b"\x00" + rgb[0].tobytes() + b"\x00" + rgb[1].tobytes()


@pytest.mark.parametrize(
    "extra",
    [["--grid", "0"], ["--duration", "-1"], ["--controller", "nope"], ["--robot", "zz"]],
    ids=["grid", "duration", "controller", "robot"],
)
def test_basin_bad_arguments_exit_2(tmp_path, capsys, extra):
    out = tmp_path / "b.json"
    assert (
        main(["basin", write(tmp_path, U_SCENARIO), "--out", str(out), "--grid", "2", *extra]) == 2
    )
    assert capsys.readouterr().err.startswith("error:")
    assert not out.exists()


def test_basin_bad_suffix_exits_2(tmp_path):
    assert main(["basin", write(tmp_path, U_SCENARIO), "--out", str(tmp_path / "b.txt")]) == 2


def _builtin(name: str) -> Path:
    from sandbox.scenario.catalog import scenario_dir

    return scenario_dir() / name


@pytest.mark.parametrize(
    ("name", "kind", "eig", "krq"),
    [
        ("ch2_example1_saddle.json", "saddle", [7.5025, -32.9123], 0.2084),
        ("ch2_example2_local_min.json", "local_minimum", [-2.0, -32.9123], 0.0),
    ],
)
def test_builtin_thesis_examples(name, kind, eig, krq, capsys):
    path = _builtin(name)
    assert path.is_file(), path
    assert main(["analyze", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    on_axis = [p for p in doc["stationary_points"] if abs(p["position"][0]) < 1e-6]
    (p,) = on_axis
    assert p["position"][1] == pytest.approx(22.7986, abs=5e-5)
    assert p["kind"] == kind == p["curvature_test"]
    assert p["eigenvalues"] == pytest.approx(eig, rel=2e-4)
    assert p["kaq"] == pytest.approx(0.0439, rel=2e-3)
    assert p["krq"] == pytest.approx(krq, rel=2e-3, abs=1e-12)


def test_field_gains_default_to_pfm_for_controllers_without_them():
    from dataclasses import replace as dc_replace

    from pydantic import BaseModel

    from sandbox.core.controllers import get_controller
    from sandbox.core.geometry import Circle
    from sandbox.report.analysis import analyze_setup
    from tests.engine_util import point_mass_setup

    class NoGains(BaseModel):
        k: float = 3.0

    setup = point_mass_setup(
        [(1.0, 1.0)], (9.0, 9.0), [Circle((5.0, 5.0), 1.0)], bounds=((0, 0), (10, 10))
    )
    spec = dc_replace(get_controller("pfm"), kind="other", params=NoGains)
    robot = dc_replace(setup.robots[0], controller=spec, controller_params=NoGains())
    doc = analyze_setup(dc_replace(setup, robots=(robot,)))
    assert doc["field"]["pfm_defaults"] == ["k1", "k2", "D"]
    assert (doc["field"]["k1"], doc["field"]["k2"], doc["field"]["D"]) == (1.0, 100.0, 1.5)
    assert doc["conditions"] == [] or all(c["id"] != "lemma-2.3.1-2" for c in doc["conditions"])
