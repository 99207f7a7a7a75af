"""One browser tab's session: its state, command queue and simulation loop thread.

Threads: viser calls GUI/scene callbacks on its thread pool (or event loop); they
only :meth:`Session.put` commands.  The session's own thread (``session-<id>``)
is the only one that touches the :class:`~sandbox.session.state.SessionState` and this
client's scene and GUI handles.  Each iteration it

1. drains the queue and applies the commands in order (repeated drags of one
   object coalesce to the last position; drag phases go through
   :meth:`~sandbox.ui.scene.SceneView.drag`, which keeps the grab bookkeeping and
   turns them into moves),
2. advances the simulation by ``speed × elapsed`` seconds within a wall-time budget,
3. publishes one frame inside ``client.atomic()``: scene poses, field overlays (only
   recomputed when something they depend on changed), panel, plots,

then sleeps until the next frame *or* the next command, whichever comes first, so a
drag is applied as soon as it arrives.  A second thread (``session-<id>-analysis``)
searches stationary points off the frame path.  :meth:`Session.stop` ends both.
"""

from __future__ import annotations

import collections
import threading
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import viser

from sandbox.report.framing import CameraPose, camera_pose, world_extent
from sandbox.session import commands as c
from sandbox.session.loader import Loaded, ScenarioChoice
from sandbox.session.pacing import Pacer
from sandbox.session.state import SessionState
from sandbox.ui.analysisview import AnalysisView
from sandbox.ui.authorpanel import AuthorPanel
from sandbox.ui.fieldview import FieldView, LatestWorker
from sandbox.ui.guard import OnceLog, install_gui_guard
from sandbox.ui.panel import Panel
from sandbox.ui.plots import Plots, set_text, status_text
from sandbox.ui.scene import SceneView
from sandbox.ui.teach import AnalysisPanel, add_shortcuts
from sandbox.ui.watchdog import Heartbeat
from sandbox.ui.wire import WireMeter

__all__ = [
    "MAX_ERRORS_KEPT",
    "CameraPose",
    "Session",
    "camera_pose",
    "frame_camera",
    "keep_top_down",
    "world_extent",
]

#: Tracebacks a session keeps (:attr:`Session.errors`).
MAX_ERRORS_KEPT = 50


def keep_top_down(client: viser.ClientHandle, position: object, look_at: object) -> bool:
    """Turn a 2-D view the browser reports rotated back to straight down (pan and zoom
    kept); True if it was rotated."""
    cam = client.camera
    target = np.asarray(look_at, dtype=float)
    d = np.asarray(position, dtype=float) - target
    n = float(np.linalg.norm(d))
    if n <= 0 or d[2] / n > 0.99999:
        return False
    with client.atomic():
        cam.up_direction = (0.0, 0.0, 1.0)
        cam.position = tuple(target + np.array([0.0, -1e-3 * n, n]))  # moves look_at too
        cam.look_at = tuple(target)
    return True


def canvas_size(client: viser.ClientHandle) -> tuple[int, int] | None:
    """The client's canvas size in pixels, once the browser has reported it."""
    cam = client.camera
    if cam.update_timestamp == 0.0 or cam.image_height <= 0:
        return None
    return int(cam.image_width), int(cam.image_height)


def frame_camera(client: viser.ClientHandle, bounds: tuple[np.ndarray, np.ndarray]) -> None:
    """Point the client's camera at ``bounds`` (:func:`camera_pose`)."""
    cam = client.camera
    aspect = 1.4
    for _ in range(20):  # the browser reports its canvas size shortly after connecting
        if cam.update_timestamp != 0.0 and cam.image_height > 0:
            aspect = max(0.3, cam.aspect)
            break
        time.sleep(0.05)
    pose = camera_pose(bounds, aspect)
    with client.atomic():
        cam.fov = pose.fov
        cam.up_direction = (0.0, 0.0, 1.0)
        cam.position = pose.position  # moves look_at too: set look_at after it
        cam.look_at = pose.look_at
        cam.near = pose.near
        cam.far = pose.far


class Session:
    """A tab's sandbox; see the module docstring.

    ``client`` may be ``None`` for a headless session (tests, benchmarks): the loop
    then runs without publishing.
    """

    def __init__(
        self,
        client: viser.ClientHandle | None,
        choices: list[ScenarioChoice],
        initial: Path | Loaded | None,
        *,
        fps: float = 60.0,
        workdir: Path | None = None,
    ) -> None:
        self.client = client
        self.queue = c.CommandQueue()
        self.state = SessionState(choices, initial, workdir=workdir)
        self.fps = fps
        self.pacer = Pacer(fps)
        #: Bytes sent to this tab (set by the app; idle for headless sessions).
        self.meter = WireMeter()
        cid = client.client_id if client is not None else id(self)
        self.name = f"session-{cid}"
        self.frames = 0
        self.latencies: collections.deque[float] = collections.deque(maxlen=300)
        #: The latest tracebacks of this session's loop (bounded: a frame that fails
        #: every time must not grow the session without end).
        self.errors: collections.deque[str] = collections.deque(maxlen=MAX_ERRORS_KEPT)
        self.log_once = OnceLog(self.name)
        self.ready = threading.Event()
        self._stop = threading.Event()
        self._worker: LatestWorker | None = None
        self._field_worker: LatestWorker | None = None
        self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
        self.panel: Panel | None = None
        self.plots: Plots | None = None
        self.view: SceneView | None = None
        self.field: FieldView | None = None
        self.analysis: AnalysisView | None = None
        self.analysis_panel: AnalysisPanel | None = None
        self.author: AuthorPanel | None = None
        self._loading: viser.GuiMarkdownHandle | None = None
        self._heartbeat: Heartbeat | None = None
        self._scene_rev = -1
        self._frame_rev = 0
        self._view_rev = 0
        self._framed_size: tuple[int, int] | None = None
        self._framed_pose: np.ndarray | None = None
        #: The camera as the browser last had it before the latest framing: reports
        #: of it were sent before the browser applied the framing (stale).
        self._stale: np.ndarray | None = None

    # -- control (any thread) ------------------------------------------------

    def start(self) -> Session:
        self._thread.start()
        return self

    def put(self, command: c.Command) -> None:
        """Enqueue a command; safe from any thread."""
        self.queue.put(command)

    def stop(self, timeout: float = 3.0) -> None:
        """End the loop and the analysis thread; waits up to ``timeout`` s."""
        self._stop.set()
        self.queue.put(c.Pause())  # wake the loop
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout)
        for worker in (self._worker, self._field_worker):
            if worker is not None:
                worker.stop(timeout)
        if self.analysis is not None:
            self.analysis.stop(timeout)

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    # -- the loop (session thread) -------------------------------------------

    def _build(self) -> None:
        client = self.client
        assert client is not None
        self._worker = LatestWorker(f"{self.name}-analysis")
        self._field_worker = LatestWorker(f"{self.name}-field")
        self._loading = client.gui.add_markdown("⏳ **Loading the scenario…**", order=-1)
        with client.atomic():
            client.gui.configure_theme(
                show_share_button=False,
                brand_color=(33, 102, 214),
                control_width="large",
            )
            client.gui.set_panel_label("Reactive Control Sandbox")
            client.gui.main_panel.dock_right()
            client.scene.set_up_direction("+z")
            client.scene.configure_default_lights(cast_shadow=False)
            self.panel = Panel(client.gui, self.state, self.put)
            self.author = AuthorPanel(client.gui, client.scene, self.put)
            self.plots = Plots(client.gui)
            self.view = SceneView(client.scene, self.put)
            self.field = FieldView(client.scene, self._field_worker)
            self.analysis = AnalysisView(client.scene, self._worker, self.put, self.view.layout)
            self.analysis_panel = AnalysisPanel(client.gui, self.put)
            add_shortcuts(client.gui, self.put)
            self._heartbeat = Heartbeat(client.gui)
        client.camera.on_update(
            lambda cam: self.put(c.CameraMoved(tuple(cam.position), tuple(cam.look_at)))
        )
        install_gui_guard(
            client,
            lambda message: self.put(c.Refused(message)),
            lambda tb: self.log_once("gui input check", tb),
        )

    def _run(self) -> None:
        try:
            if self.client is not None:
                self._build()
        except Exception:
            self.errors.append(traceback.format_exc())
            self.log_once("build", self.errors[-1])
        self.ready.set()
        last = time.perf_counter()
        while not self._stop.is_set():
            start = time.perf_counter()
            try:
                applied = self.queue.drain()
                for command in applied:
                    self._apply(command)
                if self._stop.is_set():
                    break
                elapsed = min(start - last, 0.25)
                last = start
                engine0 = self.state.engine_seconds
                steps = self.state.advance(elapsed, budget=self.pacer.budget())
                if self.client is not None:
                    self._publish()
                now = time.perf_counter()
                for command in applied:
                    if not isinstance(command, c.CameraMoved):
                        self.latencies.append(now - command.issued)
                self.frames += 1
                self.pacer.record(now - start, self.state.engine_seconds - engine0, steps)
                self.pacer.adapt(self.state.playing and self.state.behind)
            except Exception:  # never let one bad frame kill the tab
                msg = traceback.format_exc()
                self.errors.append(msg)
                self.log_once("frame", msg)
                self.state.playing = False
                self._notify("Internal error", msg.strip().splitlines()[-1])
            idle = not self.state.playing
            wait = (0.25 if idle else self.pacer.interval) - (time.perf_counter() - start)
            if self.state.playing and self.state.behind:
                wait = 0.0  # the engine owes steps: no idle time between frames
            self.queue.wait(max(0.0, wait))

    def _apply(self, command: c.Command) -> None:
        """Apply one command: the tab's own (a stationary point selected, the camera, a
        drag phase) here, by the table :data:`_OWN`; every other one in the state."""
        own = next((_OWN[k] for k in type(command).__mro__ if k in _OWN), None)
        if own is None:
            self.state.apply(command)
        else:
            own(self, command)

    def _select_point(self, command: c.SelectPoint) -> None:
        if self.analysis is not None:
            self.analysis.select(command.index)

    def _drag(self, command: c.DragCommand) -> None:
        """A drag phase: the scene view, which owns the grabs, turns it into a move."""
        move = self.view.drag(command) if self.view is not None else None
        if move is not None:
            self.state.apply(move)

    def _camera_reported(self, report: c.CameraMoved) -> None:
        """Keep a 2-D view top-down: a rotation the browser reports is turned back.

        The browser reports only the moves its user makes; a report of the camera it
        had before the latest framing was sent before it applied the framing and is
        ignored.
        """
        if self.client is None:
            return
        pose = np.concatenate([report.position, report.look_at])
        if self._stale is not None and np.allclose(pose, self._stale, rtol=1e-5, atol=1e-6):
            return
        if self.state.dim == 2 and keep_top_down(self.client, report.position, report.look_at):
            self._framed_pose = None

    def _notify(self, title: str, body: str, color: str = "red") -> None:
        if self.client is not None:
            self.client.add_notification(  # type: ignore[call-overload]
                title, body, color=color, auto_close_seconds=8.0, with_close_button=True
            )

    def _publish(self) -> None:
        client, state = self.client, self.state
        assert client is not None and self.view is not None and self.field is not None
        assert self.panel is not None and self.plots is not None
        rebuild = state.scene_rev != self._scene_rev
        reframe = state.frame_rev != self._frame_rev or state.view_rev != self._view_rev
        self._frame_rev, self._view_rev = state.frame_rev, state.view_rev
        with client.atomic():
            for notice in state.notices:
                self._notify(notice.title, notice.body, notice.color)
            state.notices.clear()
            if rebuild:
                self._scene_rev = state.scene_rev
                self.view.build(state)
                self.field.clear()
                if self.analysis is not None:
                    self.analysis.clear()
            self.view.update(state)
            self.field.update(state)
            if self.analysis is not None and self.analysis_panel is not None:
                self.analysis.update(state, self.field.grid)
                self.analysis_panel.sync(self.analysis)
            if self._loading is not None:
                self._loading.remove()
                self._loading = None
            if self._heartbeat is not None:
                self._heartbeat.beat()
            self.panel.sync(state)
            if self.author is not None:
                self.author.sync(state)
            for name, content in state.document.downloads:
                client.send_file_download(name, content, save_immediately=True)
            state.document.downloads.clear()
            set_text(self.panel.status, status_text(state))
            self.plots.update(state, time.perf_counter())
        # The canvas shrinks once the docked panel appears, and windows get resized:
        # frame again when the size changes, unless the user has moved the camera.
        size = canvas_size(client)
        if not reframe and size != self._framed_size and self._framed_pose is not None:
            cam = client.camera
            pose = np.concatenate([cam.position, cam.look_at])
            reframe = bool(np.allclose(pose, self._framed_pose, rtol=1e-4, atol=1e-6))
            self._framed_size = size
        if reframe and state.setup is not None:
            cam = client.camera
            if cam.update_timestamp != 0.0:
                self._stale = np.concatenate([cam.position, cam.look_at])
            scenario = state.document.scenario
            view = scenario.view if scenario is not None else None  # the file's own framing
            frame_camera(client, world_extent(state.setup, view=view))
            self._framed_size = canvas_size(client)
            cam = client.camera
            self._framed_pose = np.concatenate([cam.position, cam.look_at])


#: The commands a tab applies itself (a type not listed goes to its nearest listed base,
#: then to :meth:`~sandbox.session.state.SessionState.apply`).
_OWN: dict[type[c.Command], Callable[[Session, Any], None]] = {
    c.SelectPoint: Session._select_point,
    c.CameraMoved: Session._camera_reported,
    c.DragCommand: Session._drag,
}
