"""Replays you can mail: a run recorded into one self-contained HTML file.

:func:`record_replay` runs a setup headless and draws every frame with the live
UI's own renderers (:class:`~sandbox.ui.scene.SceneView` for the obstacles,
targets, robots, trails and the telemetry markers — planned goal (2.3.3), virtual
goal (3.2.12) —, :class:`~sandbox.ui.fieldview.FieldView` for the level curves of
the composite potential ``P = Pa + Pr`` ((2.1.3), (2.1.5)), the highlighted
contour a controller follows and the repelling regions) into the scene of a
private viser server bound to the loopback, whose scene serializer records the
messages with the playback time between them (``insert_sleep``).  viser's
``as_html`` then writes its bundled client (one inline HTML document, no external
script, style or font) with the recording embedded as base64: the file plays in a
browser with no server and no network.

Frames are subsampled: one every ``1/fps`` s of playback, so the file grows with
the playback length, not with the number of steps; the trail keeps
:data:`TRAIL_POINTS_PER_FRAME` points per frame.  Playback runs at ``speed``
simulated seconds per second (1 = real time); by default a run longer than
:data:`MAX_PLAYBACK` s is sped up to fit.
"""

from __future__ import annotations

import contextlib
import io
import math
import socket
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import viser

from sandbox.report.framing import camera_pose, world_extent
from sandbox.session import commands as c
from sandbox.session.loader import Loaded
from sandbox.session.state import SessionState
from sandbox.sim.engine import Setup
from sandbox.ui.fieldview import FieldView
from sandbox.ui.scene import SceneView

__all__ = ["MAX_PLAYBACK", "Replay", "ReplayOptions", "record_replay"]

#: Longest default playback (s): a longer run is sped up to fit.
MAX_PLAYBACK = 60.0
#: Trail points sampled per recorded frame (the trail drops those < span/2000 apart).
TRAIL_POINTS_PER_FRAME = 4
#: Playback seconds between two recomputations of a moving field.
FIELD_PERIOD = 0.5


@dataclass(frozen=True)
class ReplayOptions:
    """How a run is recorded.

    Attributes:
        fps: recorded frames per second of playback.
        speed: simulated seconds per playback second; ``None`` picks 1 (real
            time), or the smallest "nice" factor that keeps the playback within
            :data:`MAX_PLAYBACK` s.
        duration: simulated seconds (default: the setup's ``sim.duration``).
        overlays: overlay toggles to change from the live UI's defaults.
    """

    fps: float = 20.0
    speed: float | None = None
    duration: float | None = None
    overlays: tuple[tuple[str, bool], ...] = ()


@dataclass(frozen=True)
class Replay:
    """A recorded run.

    Attributes:
        html: the self-contained HTML document.
        frames: frames recorded.
        sim_time: simulated seconds covered.
        speed: simulated seconds per playback second.
        playback: playback length (s).
        trails: per robot, its sampled positions ``(n, dim)`` (for thumbnails).
        reached: per robot, whether it reached its goal.
    """

    html: str
    frames: int
    sim_time: float
    speed: float
    playback: float
    trails: tuple[np.ndarray, ...]
    reached: tuple[bool, ...]

    @property
    def size(self) -> int:
        """Bytes of the HTML file (UTF-8)."""
        return len(self.html.encode("utf-8"))


def playback_speed(duration: float, speed: float | None) -> float:
    """``speed``, or real time unless the playback would pass :data:`MAX_PLAYBACK` s,
    then the smallest of 2, 5, 10, 20, 50, … that fits."""
    if speed is not None:
        if not math.isfinite(speed) or speed <= 0:
            raise ValueError("the playback speed must be a finite number > 0")
        return float(speed)
    wanted = duration / MAX_PLAYBACK
    if wanted <= 1.0:
        return 1.0
    decade = 10.0 ** math.floor(math.log10(wanted))
    return next(m * decade for m in (1.0, 2.0, 5.0, 10.0) if m * decade >= wanted)


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _corners(setup: Setup) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Where the caption and the clock go: the top-left and top-right of the scene."""
    lo, hi = world_extent(setup)
    z = 0.0 if len(lo) == 2 else float(hi[2])
    return (float(lo[0]), float(hi[1]), z), (float(hi[0]), float(hi[1]), z)


def _captions(
    view: SceneView, setup: Setup, caption: str, clock: str
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Where the caption and the clock go, their boxes reserved in the scene's layout:
    side by side above the scene, or the clock a row higher when they would meet."""
    left, right = _corners(setup)
    layout = view.layout
    w, h = layout.size(caption, 0.9)
    wc, _ = layout.size(clock, 0.9)
    x0, y, z = left
    x1 = right[0]
    if x0 + w > x1 - wc:  # the caption would run into the clock: the clock goes up
        right = (x1, y + 1.1 * h, z)
    layout.reserve("replay", "caption", (x0, y, x0 + w, y + h))
    layout.reserve("replay", "clock", (x1 - wc, right[1], x1, right[1] + h))
    return left, right


def record_replay(
    loaded: Loaded,
    options: ReplayOptions | None = None,
    *,
    progress: Callable[[float], None] | None = None,
) -> Replay:
    """Run ``loaded``'s setup from ``t = 0`` and record it (see the module docstring).

    ``progress`` is called with the fraction of the run done, about every 1 %.
    """
    options = options or ReplayOptions()
    setup = loaded.setup
    if options.duration is not None:
        setup = replace(setup, config=replace(setup.config, duration=float(options.duration)))
        loaded = replace(loaded, setup=setup)
    duration = float(setup.config.duration)
    speed = playback_speed(duration, options.speed)
    if not math.isfinite(options.fps) or options.fps <= 0:
        raise ValueError("fps must be a finite number > 0")
    dt = float(setup.config.dt)
    per_frame = max(1, round(speed / options.fps / dt))
    sub = max(1, math.ceil(per_frame / TRAIL_POINTS_PER_FRAME))
    total_steps = max(1, math.ceil(duration / dt - 1e-9))

    with contextlib.redirect_stdout(io.StringIO()):  # viser's banner
        server = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        serializer = server.get_scene_serializer()
        scene = server.scene
        scene.set_up_direction("+z")
        scene.configure_default_lights(cast_shadow=False)
        pose = camera_pose(world_extent(setup), aspect=16 / 9)
        cam = server.initial_camera
        cam.fov, cam.up = pose.fov, (0.0, 0.0, 1.0)
        cam.position, cam.look_at = pose.position, pose.look_at
        cam.near, cam.far = pose.near, pose.far

        state = SessionState([], loaded)
        for name, on in options.overlays:
            state.apply(c.SetOverlay(name, on))
        clock = [0.0]
        view = SceneView(scene, lambda _command: None)
        field = FieldView(scene, None, clock=lambda: clock[0], period=FIELD_PERIOD)
        view.build(state)
        kind = state.controller_kind() or "?"
        caption = f"{loaded.title} · {kind} · {_speed_text(speed)}"
        left, right = _captions(view, setup, caption, f"t = {duration:.1f} s")
        scene.add_label(
            "/sandbox/replay/caption", caption, position=left, anchor="bottom-left",
            font_screen_scale=0.9,
        )  # fmt: skip
        clock_label = scene.add_label(
            "/sandbox/replay/time", "t = 0.0 s", position=right, anchor="bottom-right",
            font_screen_scale=0.9,
        )  # fmt: skip
        frames, steps, reported = 0, 0, -1
        while True:
            view.update(state)
            field.update(state)
            assert state.sim is not None
            clock_label.text = f"t = {state.sim.t:.1f} s"
            frames += 1
            if steps >= total_steps or state.sim.done():
                break
            n = min(per_frame, total_steps - steps)
            taken = 0
            while taken < n:
                k = min(sub, n - taken)
                state.apply(c.Step(count=k))
                taken += k
            steps += n
            serializer.insert_sleep(n * dt / speed)
            clock[0] += n * dt / speed
            if progress is not None and int(100 * steps / total_steps) > reported:
                reported = int(100 * steps / total_steps)
                progress(steps / total_steps)
        serializer.insert_sleep(1.0)  # hold the last frame a moment before looping
        html = serializer.as_html()
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
    sim = state.sim
    return Replay(
        html=html,
        frames=frames,
        sim_time=float(sim.t),
        speed=speed,
        playback=clock[0],
        trails=tuple(t.points(0) for t in state.trails),
        reached=tuple(bool(np.isfinite(v)) for v in sim.time_to_goal),
    )


def _speed_text(speed: float) -> str:
    return "real time" if speed == 1.0 else f"{speed:g}× real time"
