"""The tabs of :mod:`benchmarks.loadtest`: a headless Chromium page (:class:`PageTab`)
and a protocol-level client that speaks viser's messages (:class:`WsTab`).

Each interaction is a generator that yields the pause (s) after each of its steps,
so one thread interleaves every tab's interactions, each step ≥ 150 ms after the
last; a tab can be closed between two steps (mid-drag, mid-run).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Iterator
from typing import Any

import msgspec
import numpy as np
import viser

from sandbox.core.controllers import CONTROLLERS
from sandbox.session.inputs import gain_label
from sandbox.ui.app import SandboxApp
from sandbox.ui.tab import Session

__all__ = ["GAP", "PageTab", "Tab", "WsTab"]

GAP = 0.15  #: seconds between one tab's interactions (viser throttles input)
Steps = Iterator[float]  #: an interaction, step by step: yields the pause after each


class Tab:
    """One tab; subclasses say how its input reaches the server."""

    kind = "tab"

    def __init__(self, app: SandboxApp, rng: np.random.Generator) -> None:
        self.app, self.rng = app, rng
        self.before = {id(s) for s in app.session_list()}
        self.session: Session | None = None
        self.closed = False
        self._ready = False

    def ready(self) -> bool:
        if not self._ready:
            self._ready = self._up()
        return self._ready

    def _up(self) -> bool:
        if self.session is None:
            new = [s for s in self.app.session_list() if id(s) not in self.before]
            self.session = new[0] if new else None
        s = self.session
        return s is not None and s.panel is not None and s.view is not None and s.frames > 2

    def grab(self) -> tuple[Any, np.ndarray] | None:
        """Obstacle 0's scene node and a world point inside it."""
        s = self.session
        if s is None or s.view is None or not s.view.obstacles or s.state.setup is None:
            return None
        rep = s.state.setup.world.obstacles[0].shape.to_shapely().representative_point()
        return s.view.obstacles[0], np.array([rep.x, rep.y, 0.0])

    def new_gain(self) -> tuple[str, float] | None:
        """A float gain of the controller in force and a new value for it (may be refused)."""
        s = self.session
        if s is None or s.state.setup is None:
            return None
        params = s.state.setup.robots[0].controller_params
        names = [n for n in type(params).model_fields if type(getattr(params, n)) is float]
        if not names:
            return None
        name = str(self.rng.choice(names))
        return name, float(getattr(params, name)) * float(self.rng.choice([0.5, 0.8, 1.25, 2.0]))

    def step(self) -> Steps:
        """One interaction chosen at random."""
        acts: list[Callable[[], Steps]] = [self.toggle, self.toggle, self.drag, self.drag]
        acts += [self.controller, self.gain, *self.faults()]
        yield from acts[int(self.rng.integers(len(acts)))]()

    def faults(self) -> list[Callable[[], Steps]]:
        return []

    def close_mid_run(self) -> Steps:
        if self.session is not None and not self.session.state.playing:
            yield from self.toggle()
        yield 1.0
        self.close()

    def close_mid_drag(self) -> Steps:
        yield from self.drag(close_at=3)
        self.close()  # no obstacle to drag: closed all the same

    def toggle(self) -> Steps:
        raise NotImplementedError

    def drag(self, close_at: int | None = None) -> Steps:
        raise NotImplementedError

    def controller(self) -> Steps:
        raise NotImplementedError

    def gain(self) -> Steps:
        raise NotImplementedError

    def close(self) -> None:
        self.closed = True


class WsTab(Tab):
    """A protocol-level client: viser's messages over a websocket, drained by a thread."""

    kind = "protocol"

    def __init__(self, app: SandboxApp, rng: np.random.Generator) -> None:
        from websockets.sync.client import connect

        super().__init__(app, rng)
        self.ws = connect(
            f"ws://127.0.0.1:{app.port}",
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            origin=f"http://127.0.0.1:{app.port}",  # type: ignore[arg-type]
            max_size=None,
        )
        threading.Thread(target=self._drain, daemon=True).start()
        self.send(
            "ViewerCameraMessage", wxyz=(1.0, 0.0, 0.0, 0.0), position=(20.0, 20.0, 200.0),
            fov=0.2, near=1.0, far=2000.0, image_height=860, image_width=1000,
            look_at=(20.0, 20.0, 0.0), up_direction=(0.0, 0.0, 1.0),
        )  # fmt: skip

    def _drain(self) -> None:
        try:
            while True:
                self.ws.recv()
        except Exception:  # closed
            return

    def send(self, kind: str, **fields: object) -> None:
        self.ws.send(msgspec.msgpack.encode({"type": kind, **fields}))

    def set(self, handle: Any, value: object) -> None:
        self.send("GuiUpdateMessage", uuid=handle._impl.uuid, updates={"value": value})

    def toggle(self) -> Steps:
        s = self.session
        assert s is not None and s.panel is not None
        self.set(s.panel.pause if s.state.playing else s.panel.play, True)
        yield GAP

    def drag(self, close_at: int | None = None) -> Steps:
        g = self.grab()
        if g is None:
            yield GAP
            return
        node, p0 = g
        delta = self.rng.uniform(-0.5, 0.5, 3) * np.array([1.0, 1.0, 0.0])
        for k, phase in enumerate(["start"] + ["update"] * 6 + ["end"]):
            if k == close_at:
                self.close()
                return
            p = tuple(float(v) for v in p0 + delta * k / 7)
            self.send(
                "SceneNodeDragMessage", phase=phase, name=node.name, instance_index=None,
                start_position=tuple(p0.tolist()), start_screen_pos=(0.0, 0.0),
                end_position=p, end_screen_pos=(0.0, 0.0), button="left", modifier=None,
            )  # fmt: skip
            yield GAP

    def controller(self) -> Steps:
        assert self.session is not None and self.session.panel is not None
        self.set(self.session.panel.controller, str(self.rng.choice(list(CONTROLLERS))))
        yield 0.5

    def gain(self) -> Steps:
        s, g = self.session, self.new_gain()
        gains = s.panel._gains if s is not None and s.panel is not None else None
        if g is not None and gains is not None:
            handle = gains._rows.get(g[0], (None,))[0]
            if handle is not None:
                self.set(handle, g[1])
        yield GAP

    def faults(self) -> list[Callable[[], Steps]]:
        return [self.malformed]

    def malformed(self) -> Steps:
        s = self.session
        assert s is not None and s.panel is not None
        gains = s.panel._gains
        bad: list[tuple[Any, object]] = [(s.panel.speed, "nan×"), (s.panel.controller, "nope")]
        if gains is not None and gains.handles:
            bad += [(gains.handles[0], math.nan), (gains.handles[0], math.inf)]
        handle, value = bad[int(self.rng.integers(len(bad)))]
        self.set(handle, value)
        yield GAP
        self.ws.send(b"\x00\x01 not msgpack")
        yield GAP

    def close(self) -> None:
        if not self.closed:
            super().close()
            self.ws.close()


class PageTab(Tab):
    """A headless Chromium page driven with its real mouse and widgets."""

    kind = "chromium"

    def __init__(self, app: SandboxApp, rng: np.random.Generator, browser: Any) -> None:
        super().__init__(app, rng)
        self.context = browser.new_context(viewport={"width": 1400, "height": 860})
        self.context.set_default_timeout(5_000)
        self.page = self.context.new_page()
        self.page.goto(app.url, wait_until="commit", timeout=60_000)
        self.misses = 0  #: widget or mouse actions the page did not take (not server errors)

    def _up(self) -> bool:
        return super()._up() and self.page.get_by_text("Play", exact=True).is_visible()

    def _try(self, act: Callable[[], object]) -> None:
        try:
            act()
        except Exception:
            self.misses += 1

    def toggle(self) -> Steps:
        s = self.session
        name = "Pause" if s is not None and s.state.playing else "Play"
        self._try(
            lambda: self.page.get_by_role("button", name=name, exact=True).click(timeout=2000)
        )
        yield GAP

    def to_page(self, p: np.ndarray) -> tuple[float, float]:
        """Page pixel of world point ``p`` for the top-down 2-D camera."""
        assert self.session is not None and self.session.client is not None
        cam = self.session.client.camera
        rects = self.page.evaluate(
            "[...document.querySelectorAll('canvas')].map(c => {"
            "const r = c.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; })"
        )
        x0, y0, w, h = max(rects, key=lambda r: r[2] * r[3])
        box = {"x": x0, "y": y0, "width": w, "height": h}
        dist = float(np.linalg.norm(cam.position - cam.look_at))
        ppm = box["height"] / (2.0 * dist * np.tan(cam.fov / 2.0))
        x = box["x"] + box["width"] / 2 + (p[0] - cam.look_at[0]) * ppm
        return float(x), float(box["y"] + box["height"] / 2 - (p[1] - cam.look_at[1]) * ppm)

    def drag(self, close_at: int | None = None) -> Steps:
        g = self.grab()
        if g is None:
            yield GAP
            return
        x, y = self.to_page(g[1])
        dx, dy = self.rng.uniform(-40.0, 40.0, 2)
        m = self.page.mouse
        self._try(lambda: (m.move(x, y), m.down()))
        for k in range(1, 8):
            yield GAP
            if k == close_at:
                self.close()
                return
            self._try(lambda k=k: m.move(x + dx * k / 7, y + dy * k / 7))  # type: ignore[misc]
        self._try(m.up)
        yield GAP

    def controller(self) -> Steps:
        self._try(lambda: self.page.get_by_label("Controller", exact=True).click(timeout=2000))
        yield GAP
        name = str(self.rng.choice(list(CONTROLLERS)))
        self._try(
            lambda: self.page.get_by_role("option", name=name, exact=True).click(timeout=2000)
        )
        yield 0.5

    def gain(self) -> Steps:
        g = self.new_gain()
        if g is not None:
            row = self.page.locator(
                f"xpath=//label[normalize-space(.)='{gain_label(g[0])}']"
                "/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
            )
            box = row.locator("input.mantine-NumberInput-input").first
            self._try(
                lambda: (box.fill(f"{g[1]:.6g}", timeout=2000), box.press("Enter", timeout=2000))
            )
        yield GAP

    def close(self) -> None:
        if not self.closed:
            super().close()
            self.context.close()
