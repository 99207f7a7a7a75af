"""The panel's "Download replay (HTML)" button: the current run as an offline replay.

A click takes a snapshot of the tab's run — its setup as edited now (world,
robots, controllers, gains), the overlays switched on and the time reached — and
records it on a worker thread with :func:`sandbox.ui.replay.record_replay`,
re-simulated from ``t = 0`` up to the time reached (or over the whole
``sim.duration`` when the run is still at ``t = 0``).  The file is then sent to
that browser as a download (``client.send_file_download``); a notification shows
the progress.  One export per tab at a time.

The snapshot reads three references the session thread owns (``setup`` is
immutable, ``overlays`` is copied, ``sim.t`` a float) and never writes to the
state, so the session loop goes on while the export runs.
"""

from __future__ import annotations

import re
import threading
from dataclasses import replace
from typing import Any

import viser

from sandbox.session.loader import Loaded, from_setup
from sandbox.session.state import SessionState
from sandbox.ui.replay import ReplayOptions, record_replay

__all__ = ["add_replay_button", "replay_request"]


def replay_request(state: SessionState) -> tuple[Loaded, ReplayOptions] | None:
    """What a click exports now: the run's setup and the recording options."""
    setup, sim = state.setup, state.sim
    if setup is None or sim is None:
        return None
    t = float(sim.t)
    duration = t if t > 0.0 else float(setup.config.duration)
    loaded = state.loaded
    if loaded is None:
        loaded = from_setup(setup)
    doc = state.document
    loaded = replace(loaded, setup=setup, data=None if doc is None else doc.data)
    overlays = tuple(sorted(dict(state.overlays).items()))
    return loaded, ReplayOptions(duration=duration, overlays=overlays)


def _filename(loaded: Loaded, t: float) -> str:
    stem = re.sub(r"[^A-Za-z0-9_-]+", "_", loaded.name).strip("_") or "run"
    return f"{stem}-replay-{t:.0f}s.html"


def add_replay_button(gui: viser.GuiApi, state: SessionState) -> viser.GuiButtonHandle:
    """Add the button to the current GUI container (the panel's Run folder)."""
    button = gui.add_button(
        "Download replay (HTML)",
        icon=viser.Icon.FILE_DOWNLOAD,
        hint="The run so far (the whole run at t = 0), re-simulated with the current "
        "world and gains, as one HTML file that replays offline in any browser.",
    )
    busy = threading.Lock()

    @button.on_click
    def _(event: Any) -> None:
        client = event.client
        if client is None:
            return
        request = replay_request(state)
        if request is None:
            return
        if not busy.acquire(blocking=False):
            client.add_notification(
                "Replay", "An export is already running.", color="yellow", auto_close_seconds=4.0
            )
            return
        threading.Thread(
            target=_export, args=(client, request, busy), name="replay-export", daemon=True
        ).start()

    return button


def _export(
    client: viser.ClientHandle, request: tuple[Loaded, ReplayOptions], busy: threading.Lock
) -> None:
    loaded, options = request
    note = client.add_notification(
        "Recording the replay…",
        f"{loaded.title}: {options.duration:.1f} s of simulation",
        loading=True,
        with_close_button=False,
    )
    try:
        replay = record_replay(loaded, options)
        client.send_file_download(
            _filename(loaded, replay.sim_time), replay.html.encode("utf-8"), save_immediately=True
        )
        note.title = "Replay ready"
        note.body = (
            f"{replay.size / 1e6:.1f} MB, {replay.sim_time:.1f} s simulated, "
            f"{replay.frames} frames: open the downloaded file in any browser."
        )
        note.color = "green"
    except Exception as e:  # report it in the tab; the session goes on
        note.title = "Replay failed"
        note.body = f"{type(e).__name__}: {e}"
        note.color = "red"
    finally:
        note.loading = False
        note.with_close_button = True
        note.auto_close_seconds = 10.0
        busy.release()
