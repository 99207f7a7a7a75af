"""The region M and the basin map are laid where they are (issue #21, item 1).

Both images go to ``scene.add_image``; viser turns its image plane by π about x, so
the image's first row lies at the plane's −y edge. On a scene that is not symmetric
top to bottom (one disc near the top edge), the pixel at a world point must show that
point: the collision hole around the disc unshaded, the mirrored point below shaded.
The browser test (``test_ui_floor_images_browser.py``) checks the same points on
screen, which is what pins viser's convention.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any
from unittest.mock import MagicMock

import numpy as np
import pytest

from sandbox.session.loader import load
from sandbox.session.state import SessionState
from sandbox.sim.batch import LABELS
from sandbox.ui.analysisview import AnalysisView, analysis_job

#: One disc near the top edge: the picture is not symmetric top to bottom.
TOP_DISC: dict[str, Any] = {
    "version": 1,
    "name": "top-disc",
    "title": "One disc near the top edge",
    "dimension": 2,
    "bounds": {"min": [0, 0], "max": [20, 16]},
    "obstacles": [{"id": "c1", "shape": "circle", "center": [10, 12.5], "radius": 2.0}],
    "targets": [{"id": "goal", "position": [17, 2]}],
    "robots": [
        {
            "id": "r1",
            "model": {"kind": "double_integrator", "radius": 0.5, "max_speed": 2.0},
            "start": {"position": [2, 2], "velocity": [0, 0]},
            "target": "goal",
            "controller": {"kind": "pfm", "k1": 1.0, "k2": 100.0, "D": 1.5, "xi": 3.16},
        }
    ],
    "sim": {"dt": 0.02, "duration": 40.0, "goal_tolerance": 0.1, "seed": 0},
}
#: In the collision ring (outside the disc of radius 2, inside it grown by the robot's
#: radius 0.5) and its mirror about the bounds' middle height, in the free space below.
HOLE = np.array([10.0, 12.5 - 2.3])
MIRROR = np.array([10.0, 16.0 - HOLE[1]])
#: The disc's centre and its mirror, for the basin map's coarser cells.
DISC = np.array([10.0, 12.5])
DISC_MIRROR = np.array([10.0, 16.0 - 12.5])


def write_top_disc(where: Path) -> Path:
    path = where / "top_disc.json"
    path.write_text(json.dumps(TOP_DISC))
    return path


def pixel(call: Any, p: np.ndarray) -> np.ndarray:
    """The RGBA pixel an ``add_image`` call draws at world point ``p``, by viser's
    convention: row 0 at the plane's −y edge, column 0 at its −x edge."""
    img = np.asarray(call.args[1])
    w, h = float(call.args[2]), float(call.args[3])
    cx, cy = call.kwargs["position"][:2]
    col = int((p[0] - (cx - w / 2)) / w * img.shape[1])
    row = int((p[1] - (cy - h / 2)) / h * img.shape[0])
    return img[row, col]


def image_call(scene: MagicMock, name: str) -> Any:
    calls = [c for c in scene.add_image.call_args_list if c.args[0].endswith(name)]
    assert calls, f"no image {name!r} was sent to the scene"
    return calls[-1]


@pytest.fixture(scope="module")
def top_disc(tmp_path_factory: pytest.TempPathFactory) -> SessionState:
    return SessionState([], load(write_top_disc(tmp_path_factory.mktemp("top"))))


def test_region_of_attraction_is_drawn_where_it_is(top_disc: SessionState):
    state = top_disc
    assert state.setup is not None
    result = analysis_job(state.setup, 0)()
    assert result.error is None and result.mask is not None
    scene = MagicMock()
    view = AnalysisView(scene, None, lambda cmd: None)
    view.result = result
    view._draw(state, None)
    call = image_call(scene, "/region")
    assert pixel(call, HOLE)[3] == 0  # the collision hole is not in M
    assert pixel(call, MIRROR)[3] == 70  # the free point below it is
    # The image has the mask's grid: the number of shaded pixels is M's.
    assert int((np.asarray(call.args[1])[..., 3] > 0).sum()) == int(result.mask.sum())


def test_basin_map_is_drawn_where_it_is(top_disc: SessionState):
    from sandbox.sim.batch import BLOCKED, basin_map

    state = top_disc
    assert state.setup is not None
    bm = basin_map(state.setup, robot=0, grid=16)
    scene = MagicMock()
    view = AnalysisView(scene, None, lambda cmd: None)
    # As the session's basin thread hands it over: the result for the current key.
    view._basin_worker = MagicMock()
    view._key = view._asked = (0, 0)
    view._basin_key = (view._key, view._basin_gen)
    view._basin_worker.take.return_value = (view._basin_key, bm)
    state.overlays["basin"] = True
    view._update_basin(state)
    call = image_call(scene, "/basin")
    blocked = np.array(_basin_colour(BLOCKED))
    assert np.array_equal(pixel(call, DISC)[:3], blocked)
    assert not np.array_equal(pixel(call, DISC_MIRROR)[:3], blocked)


def _basin_colour(label: int) -> tuple[int, int, int]:
    from sandbox.report.style import BASIN_COLORS

    return tuple(BASIN_COLORS[LABELS[label]])


def test_cli_basin_png_is_the_right_way_up(top_disc: SessionState, tmp_path: Path):
    """The CLI's PNG (top row = largest y, as a picture is read) shows the same."""
    from PIL import Image

    from sandbox.cli.basin import COLOURS, write_basin_png
    from sandbox.sim.batch import BLOCKED, basin_map

    assert top_disc.setup is not None
    bm = basin_map(top_disc.setup, robot=0, grid=16)
    out = tmp_path / "basin.png"
    write_basin_png(bm, out)
    img = np.asarray(Image.open(out).convert("RGB"))
    h, w = img.shape[:2]

    def at(p: np.ndarray) -> np.ndarray:
        return img[int((16.0 - p[1]) / 16.0 * h), int(p[0] / 20.0 * w)]

    blocked = np.array(COLOURS[LABELS[BLOCKED]])
    assert np.array_equal(at(DISC), blocked)
    assert not np.array_equal(at(DISC_MIRROR), blocked)
