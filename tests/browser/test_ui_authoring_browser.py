"""Scenario authoring driven through headless Chromium: click to add, save, reload,
undo (button and Ctrl-Z), upload an invalid file, a name that tries to leave the
work folder, a waypoint motion whose handle is dragged with the mouse.  One page for the module (a page costs 10-40 s on a busy machine)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sandbox.session import edit_commands as e
from sandbox.ui.app import SandboxApp
from tests.browser_util import GAP_MS, Tab, free_port, require_browser, wait_for

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("authoring") / "work"


@pytest.fixture(scope="module")
def page(browser, work: Path) -> Iterator[Tab]:
    require_browser()
    app = SandboxApp(None, port=free_port(), workdir=work).start()
    t = Tab(browser, app)
    yield t
    t.close()
    app.stop()


def save_box(t: Tab) -> Any:
    """The *Save as* text box (its label is not tied to it for ``get_by_label``)."""
    return t._row("Save as").locator("input").first


def click_at(t: Tab, x: float, y: float) -> None:
    t.page.mouse.click(*t.to_page(np.array([x, y])))
    t.page.wait_for_timeout(GAP_MS)


def test_add_a_circle_by_clicking_save_and_reload_it_from_the_dropdown(page: Tab, work: Path):
    s = page.session
    n = len(s.state.setup.world.obstacles)
    page.click("Place by clicking")
    wait_for(lambda: s.state.document.armed == "circle", what="armed")
    click_at(page, 20.0, 22.0)
    wait_for(lambda: len(s.state.setup.world.obstacles) == n + 1, what="the new circle")
    circle = s.state.document.data["obstacles"][-1]
    assert circle["shape"] == "circle" and np.allclose(circle["center"], [20, 22], atol=0.3)
    page.page.get_by_text("obstacle circle1 (circle)").first.wait_for()  # its fields
    box = save_box(page)
    box.fill("with_circle")
    page.page.wait_for_timeout(GAP_MS)
    page.click("Save")
    saved = work / "with_circle.json"
    wait_for(saved.exists, what="the saved file")
    assert json.loads(saved.read_text())["obstacles"][-1]["id"] == "circle1"
    label = "Saved · Escaping local minima (Fig. 2.9/2.10) (with_circle.json)"
    wait_for(lambda: label in page.options("Scenario"), what="the saved file in the dropdown")
    # Back to the built-in file (no circle), then the saved one from the dropdown.
    page.choose("Scenario", "Ch. 2 · Escaping local minima (Fig. 2.9/2.10)")
    wait_for(lambda: len(s.state.setup.world.obstacles) == n, what="the built-in scenario")
    page.choose("Scenario", label)
    wait_for(lambda: s.state.loaded.path == saved.resolve() or s.state.loaded.path == saved,
             what="the saved scenario")  # fmt: skip
    assert s.state.setup.world.obstacles[-1].id == "circle1"
    assert np.allclose(s.state.setup.world.obstacles[-1].shape.reference, circle["center"])
    assert not s.errors


def test_undo_the_add_with_the_button_and_redo_with_ctrl_shift_z(page: Tab):
    s = page.session
    n = len(s.state.setup.world.obstacles)
    page.click("Place by clicking")
    wait_for(lambda: s.state.document.armed is not None, what="armed")
    click_at(page, 30.0, 24.0)
    wait_for(lambda: len(s.state.setup.world.obstacles) == n + 1, what="the new circle")
    page.click("Undo")
    wait_for(lambda: len(s.state.setup.world.obstacles) == n, what="undo")
    assert s.view is not None and len(s.view.obstacles) in (n, n + 1)  # redrawn next frame
    wait_for(lambda: len(s.view.obstacles) == n, what="the scene without it")
    page.page.mouse.move(*page.to_page(np.array([40.0, 40.0])))
    page.page.keyboard.press("Control+Shift+KeyZ")
    wait_for(lambda: len(s.state.setup.world.obstacles) == n + 1, what="redo (Ctrl-Shift-Z)")
    page.page.keyboard.press("Control+KeyZ")
    wait_for(lambda: len(s.state.setup.world.obstacles) == n, what="undo (Ctrl-Z)")


def test_upload_an_invalid_file_lists_its_faults_and_keeps_the_scene(page: Tab, tmp_path: Path):
    s = page.session
    before = s.state.setup
    bad = tmp_path / "bad.json"
    doc = {"version": 1, "name": "Bad!", "dimension": 2, "bounds": {"min": [0, 0], "max": [1]}}
    bad.write_text(json.dumps(doc))
    page.page.locator("input[type=file]").first.set_input_files(str(bad))
    wait_for(lambda: s.state.error is not None and "bad.json" in s.state.error, what="faults")
    page.page.get_by_text("Cannot load bad.json").first.wait_for()
    body = page.page.inner_text("body")
    for fault in ("name: must match", "bounds.max: expected 2 coordinates"):
        assert fault in body, fault
    assert s.state.setup is before


def test_a_name_that_leaves_the_work_folder_is_refused(page: Tab, work: Path, tmp_path: Path):
    before = sorted(p.name for p in work.parent.rglob("*"))
    box = save_box(page)
    box.fill("../../etc/x")
    page.page.wait_for_timeout(GAP_MS)
    page.click("Save")
    page.page.get_by_text("cannot save as '../../etc/x'").first.wait_for()
    assert sorted(p.name for p in work.parent.rglob("*")) == before
    assert not (work.parent.parent / "etc").exists()


def test_give_an_obstacle_waypoints_and_drag_one_then_undo(page: Tab):
    s = page.session
    doc = s.state.document
    k = next(i for i, o in enumerate(doc.data["obstacles"]) if o["id"] == "wall")
    s.put(e.Select("obstacles", k))  # (selecting in the panel is the add test's)
    wait_for(lambda: doc.selected == ("obstacles", k), what="the wall selected")
    page.choose("Motion", "waypoints")  # (the click waits for the wall's fields)
    wait_for(lambda: s.author is not None and len(s.author.waypoints.handles) == 2,
             what="two waypoint handles")  # fmt: skip
    assert doc.data["obstacles"][k]["motion"]["points"] == [[31.5, 13.0], [31.5, 19.0]]
    page.page.wait_for_timeout(300)  # the handles drawn
    start = page.to_page(np.array([31.5, 19.0]))
    end = page.to_page(np.array([34.5, 21.0]))
    page.drag(start, (end[0] - start[0], end[1] - start[1]), steps=3)  # waypoint 2's dot
    wait_for(lambda: doc.data["obstacles"][k]["motion"]["points"][1] != [31.5, 19.0],
             what="the dragged waypoint")  # fmt: skip
    assert np.allclose(doc.data["obstacles"][k]["motion"]["points"][1], (34.5, 21.0), atol=0.25)
    assert (
        doc.dragged is None
        and doc.history.undo_label() == "move waypoint 2 of obstacle wall (rectangle)"
    )
    s.put(e.Undo())  # (the Undo button is tested above; undo of a waypoint drag headless)
    wait_for(lambda: doc.data["obstacles"][k]["motion"]["points"][1] == [31.5, 19.0], what="undo")
