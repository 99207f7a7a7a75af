"""The region M on screen, where it is (issue #21, item 1), in Chromium.

On the top-disc scene of ``test_ui_floor_images.py``: turning the shading of M on
changes the pixels at a free point below the disc and leaves the collision ring
around the disc (nearly) as it was. Drawn mirrored, it would do the opposite.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from sandbox.session import commands as c
from sandbox.ui.app import SandboxApp
from tests.browser_util import Tab, free_port, wait_for
from tests.ui.test_ui_floor_images import HOLE, MIRROR, write_top_disc

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore:Queued a")]


def _patch(px: np.ndarray, xy: tuple[float, float], box: dict[str, float]) -> np.ndarray:
    col, row = int(xy[0] - box["x"]), int(xy[1] - box["y"])
    return px[row - 2 : row + 3, col - 2 : col + 3].reshape(-1, 3).mean(axis=0)


def test_region_of_attraction_on_screen_is_not_mirrored(browser: Any, tmp_path, monkeypatch):
    monkeypatch.setenv("REACTIVE_SANDBOX_SCENARIOS", str(tmp_path))
    path = write_top_disc(tmp_path)
    a = SandboxApp(str(path), port=free_port()).start()
    try:
        t = Tab(browser, a)
        s = t.session
        wait_for(
            lambda: s.analysis.result is not None and not s.analysis.busy,
            timeout=120,
            what="the analysis",
        )
        assert s.analysis.result.mask is not None

        def shot(on: bool) -> np.ndarray:
            rev = s.frames
            s.put(c.SetOverlay("attraction", on))
            wait_for(lambda: s.frames > rev + 3, what="frames after the toggle")
            t.page.wait_for_timeout(600)  # the image reaches the canvas
            return t.canvas_pixels()

        off, on = shot(False), shot(True)
        box = t.canvas_box()
        hole, mirror = t.to_page(HOLE), t.to_page(MIRROR)
        change_hole = np.abs(_patch(on, hole, box) - _patch(off, hole, box)).sum()
        change_mirror = np.abs(_patch(on, mirror, box) - _patch(off, mirror, box)).sum()
        figures = f"change {change_mirror:.1f} at the free point, {change_hole:.1f} in the ring"
        assert change_mirror > 20.0, f"M is not shaded at a free point of M ({figures})"
        # Mirrored, the ring would change as much as the free point (measured: 0-6 of
        # 112-116, the 0-6 from antialiasing that differs between two renders).
        assert change_hole < 0.25 * change_mirror, f"M is drawn mirrored ({figures})"
        t.close()
    finally:
        a.stop()
