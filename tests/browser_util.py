"""Helpers for the Playwright browser tests of ``reactive-sandbox serve``.

Debian's Chromium at ``/usr/bin/chromium`` is driven through the ``playwright``
package (never ``playwright install``).  Without it the tests are skipped, unless
``REQUIRE_BROWSER=1``, where they fail.
"""

from __future__ import annotations

import contextlib
import io
import os
import socket
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from benchmarks.browser import CHROMIUM, CHROMIUM_ARGS
from sandbox.session import commands as c
from sandbox.ui.app import SandboxApp
from sandbox.ui.tab import Session

VIEWPORT = {"width": 1400, "height": 860}
#: viser throttles GUI input; interactions are spaced at least this far apart (ms).
GAP_MS = 150
#: How long a page may take to show its panel (software WebGL on a busy machine).
LOAD_MS = 120_000


def require_browser() -> None:
    """Skip (or fail with ``REQUIRE_BROWSER=1``) when Chromium or Playwright is missing."""
    why = None
    if not CHROMIUM.exists():
        why = f"{CHROMIUM} not found (install Debian's chromium package)"
    else:
        try:
            import playwright.sync_api  # noqa: F401
        except ImportError:
            why = "the playwright package is not installed"
    if why is not None:
        if os.environ.get("REQUIRE_BROWSER") == "1":
            pytest.fail(f"REQUIRE_BROWSER=1 but {why}")
        pytest.skip(why)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(pred: Callable[[], Any], timeout: float = 60.0, what: str = "condition") -> Any:
    """Poll ``pred`` until truthy; its value, or an assertion error after ``timeout``
    (generous: it returns as soon as ``pred`` holds, and a busy 2-core machine is slow)."""
    deadline = time.time() + timeout
    while True:
        value = pred()
        if value:
            return value
        if time.time() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    """One Chromium process for the session; each :class:`Tab` is its own context."""
    require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="session")
def app() -> Iterator[SandboxApp]:
    """One server on the default scenario for every module that does not make its own."""
    require_browser()
    a = SandboxApp(None, port=free_port()).start()
    yield a
    a.stop()


@pytest.fixture(scope="session")
def shared_tab(browser: Any, app: SandboxApp) -> Iterator[Tab]:
    """One page on the default ``app`` for every ``tab`` test of the session (a page
    costs 20-60 s to bring up on a busy machine; :meth:`Tab.restore` resets it)."""
    t = Tab(browser, app)
    yield t
    t.close()


@pytest.fixture
def tab(shared_tab: Tab) -> Tab:
    """The module's page, restored to how it opened (see :meth:`Tab.restore`)."""
    shared_tab.restore()
    return shared_tab


class Tab:
    """One browser context + page and the server session it created."""

    def __init__(self, browser: Any, app: SandboxApp) -> None:
        before = {id(s) for s in app.session_list()}
        self.context = browser.new_context(viewport=VIEWPORT)
        self.context.set_default_timeout(60_000)  # a busy 2-core machine
        self.page = self.context.new_page()
        self.page.goto(app.url)
        self.session: Session = wait_for(
            lambda: next((s for s in app.session_list() if id(s) not in before), None),
            timeout=LOAD_MS / 1000,
            what="a new session",
        )
        assert self.session.ready.wait(60)
        wait_for(lambda: self.session.frames > 2 and self.session.view is not None, what="frames")
        wait_for(lambda: self.session.view.robots or self.session.state.setup is None, what="scene")
        # A loaded 2-core machine takes 20-40 s to bring viser's client up.
        self.page.get_by_text("Play", exact=True).wait_for(timeout=LOAD_MS)
        self.page.wait_for_timeout(800)  # camera framing and first render
        self.dismiss_notifications()
        loaded = self.session.state.loaded
        #: The scenario the page opened with (``restore`` goes back to it).
        self.label = next(
            (ch.label for ch in self.session.state.choices if loaded and ch.path == loaded.path),
            None,
        )
        self._clean = self._revs()

    def _revs(self) -> tuple[int, ...]:
        st = self.session.state
        return (st.scene_rev, st.world_rev, st.controller_rev, st.reset_rev, st.view_rev)

    def restore(self) -> None:
        """Back to the page as it opened: the scenario reloaded (world, robots, controller,
        gains, camera framing), paused at t = 0, no notifications.

        Lets tests that only edit the scenario share one page: a new browser context
        costs 10-40 s of a busy 2-core machine (viser's client loading in software GL).
        """
        s = self.session
        st = s.state
        if (
            self._revs() == self._clean
            and not st.playing
            and st.sim is not None
            and (st.sim.t == 0.0)
        ):
            self.dismiss_notifications()
            return
        assert self.label is not None, "restore needs a page opened on a scenario file"
        self._load(self.label)
        self._clean = self._revs()

    def load(self, path: str | os.PathLike[str]) -> None:
        """Open the catalog's scenario at ``path`` on this page, paused at t = 0, as a
        page opened on it starts (the next :meth:`restore` goes back to the opening one)."""
        where = Path(path).resolve()
        st = self.session.state
        label = next((ch.label for ch in st.choices if ch.path.resolve() == where), None)
        assert label is not None, f"{where} is not in the scenario dropdown"
        self._load(label)

    def _load(self, label: str) -> None:
        s = self.session
        st = s.state
        s.put(c.Pause())
        rev = st.scene_rev
        s.put(c.LoadScenario(label))
        wait_for(lambda: st.scene_rev > rev and s._scene_rev == st.scene_rev, what="the reload")
        frames = s.frames
        wait_for(lambda: s.frames > frames + 2 and s.view.robots, what="the reloaded scene")
        wait_for(lambda: s.field is not None and s.field.grid is not None, what="the field")
        self.page.get_by_text("Play", exact=True).wait_for(timeout=LOAD_MS)
        self.page.wait_for_timeout(800)  # camera framing and first render, as on opening
        self.dismiss_notifications()

    def dismiss_notifications(self) -> None:
        for b in self.page.locator(".mantine-Notification-closeButton").all():
            with contextlib.suppress(Exception):  # it may close on its own
                b.click(timeout=1000)
        self.page.wait_for_timeout(GAP_MS)

    def close(self) -> None:
        self.context.close()

    # -- the scene ------------------------------------------------------------

    def canvas_box(self) -> dict[str, float]:
        boxes = [c.bounding_box() for c in self.page.locator("canvas").all()]
        boxes = [b for b in boxes if b and b["width"] > 300]
        return max(boxes, key=lambda b: b["width"] * b["height"])

    def canvas_pixels(self) -> np.ndarray:
        from PIL import Image

        box = self.canvas_box()
        png = self.page.screenshot(clip=box)
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)

    def to_page(self, p: np.ndarray) -> tuple[float, float]:
        """Page pixel of world point ``p`` for the top-down 2-D camera."""
        cam = self.session.client.camera  # type: ignore[union-attr]
        box = self.canvas_box()
        dist = float(np.linalg.norm(cam.position - cam.look_at))
        ppm = box["height"] / (2.0 * dist * np.tan(cam.fov / 2.0))
        x = box["x"] + box["width"] / 2 + (p[0] - cam.look_at[0]) * ppm
        y = box["y"] + box["height"] / 2 - (p[1] - cam.look_at[1]) * ppm
        return float(x), float(y)

    def drag(self, start: tuple[float, float], delta: tuple[float, float], steps: int = 8) -> None:
        """A real mouse drag in ``steps`` moves spaced for viser's throttling."""
        m = self.page.mouse
        m.move(*start)
        m.down()
        self.page.wait_for_timeout(GAP_MS)
        for k in range(1, steps + 1):
            m.move(start[0] + delta[0] * k / steps, start[1] + delta[1] * k / steps)
            self.page.wait_for_timeout(GAP_MS)
        m.up()
        self.page.wait_for_timeout(GAP_MS)

    # -- the panel ------------------------------------------------------------

    def choose(self, label: str, option: str) -> None:
        """Pick ``option`` in the dropdown labelled ``label``."""
        self.page.get_by_label(label, exact=True).click()
        self.page.wait_for_timeout(GAP_MS)
        self.page.get_by_role("option", name=option, exact=True).click()
        self.page.wait_for_timeout(GAP_MS)

    def options(self, label: str) -> list[str]:
        self.page.get_by_label(label, exact=True).click()
        self.page.wait_for_timeout(GAP_MS)
        names = [o.inner_text().strip() for o in self.page.get_by_role("option").all()]
        self.page.keyboard.press("Escape")
        self.page.wait_for_timeout(GAP_MS)
        return names

    def _row(self, label: str) -> Any:
        return self.page.locator(
            f"xpath=//label[normalize-space(.)='{label}']"
            "/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
        )

    def number_box(self, label: str) -> Any:
        """The exact-value box beside the slider labelled ``label``."""
        return self._row(label).locator("input.mantine-NumberInput-input")

    def slider_thumb(self, label: str) -> Any:
        return self._row(label).get_by_role("slider")

    def click(self, button: str) -> None:
        self.page.get_by_role("button", name=button, exact=True).click()
        self.page.wait_for_timeout(GAP_MS)
