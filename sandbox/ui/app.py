"""``reactive-sandbox serve``: the viser server and its per-tab sessions.

Every browser tab (viser client) gets its own :class:`~sandbox.ui.tab.Session`
(scenario, controller, simulation, camera, GUI and scene handles, loop thread),
created in ``on_client_connect`` and stopped in ``on_client_disconnect``; nothing
is shared between tabs.  :func:`serve` binds loopback by default, prints the real
URL (viser moves to the next free port when the requested one is taken) and stops
cleanly on Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import contextlib
import io
import signal
import sys
import threading
import warnings
from pathlib import Path

import viser

from sandbox.scenario.catalog import resolve_scenario
from sandbox.session.loader import LoadError, catalog, default_path, load
from sandbox.session.savefiles import DEFAULT_WORKDIR
from sandbox.ui.guard import (
    OriginPolicy,
    guarded_serve,
    install_frame_guard,
    is_loopback,
    quiet_loop_errors,
    reachable_hosts,
)
from sandbox.ui.malloc import malloc_trim, pin_mmap_threshold
from sandbox.ui.tab import Session
from sandbox.ui.wire import meter_client

__all__ = ["SandboxApp", "serve"]


class SandboxApp:
    """The server and its sessions.

    Args:
        scenario: the scenario each new tab opens (``None``: the catalog default).
        host, port: where to bind; the bound port is :attr:`port` after :meth:`start`.
        fps: frame rate each session aims for.
        allow_origins: origins besides the page's own allowed to open the
            websocket (see :class:`~sandbox.ui.guard.OriginPolicy`).
        workdir: the folder *Save* writes to and the dropdown lists (created on the
            first save; ``None``: saving is off).
    """

    def __init__(
        self,
        scenario: str | Path | None = None,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        fps: float = 60.0,
        allow_origins: tuple[str, ...] = (),
        workdir: str | Path | None = None,
    ) -> None:
        self.scenario = resolve_scenario(str(scenario)) if scenario is not None else None
        self.workdir = Path(workdir) if workdir is not None else None
        self.host = host
        self.requested_port = port
        self.fps = fps
        self.policy = OriginPolicy(host, tuple(allow_origins))
        self.server: viser.ViserServer | None = None
        self.sessions: dict[int, Session] = {}
        self._lock = threading.Lock()

    @property
    def port(self) -> int:
        assert self.server is not None, "not started"
        return self.server.get_port()

    @property
    def url(self) -> str:
        return self.urls[0]

    @property
    def urls(self) -> list[str]:
        """Every URL the server answers on (loopback first)."""
        hosts = reachable_hosts(self.host)
        hosts = ["127.0.0.1" if h == "localhost" else h for h in hosts]
        return [f"http://{f'[{h}]' if ':' in h else h}:{self.port}" for h in hosts]

    def start(self) -> SandboxApp:
        """Start serving (returns at once; the server runs on viser's threads)."""
        install_frame_guard()
        pin_mmap_threshold()  # large temporaries mapped whole: no heap fragmentation
        with contextlib.redirect_stdout(io.StringIO()), guarded_serve(self.policy):
            server = viser.ViserServer(
                host=self.host, port=self.requested_port, label="Reactive Control Sandbox",
                verbose=False,
            )  # fmt: skip
        loop = getattr(server._websock_server, "_background_event_loop", None)
        if loop is not None:
            loop.call_soon_threadsafe(quiet_loop_errors, loop)
        # A tab that closed mid-frame: its last messages are dropped, not an error.
        warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection")
        server.gui.configure_theme(show_share_button=False)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)
        self.server = server
        return self

    def _connect(self, client: viser.ClientHandle) -> None:
        initial = self.scenario or default_path()
        choices = catalog(self.scenario, self.workdir)
        session = Session(client, choices, initial, fps=self.fps, workdir=self.workdir)
        assert self.server is not None
        session.meter = meter_client(self.server, client)
        with self._lock:
            old = self.sessions.pop(client.client_id, None)
            self.sessions[client.client_id] = session
        if old is not None:
            old.stop()
        session.start()

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.stop()
            # glibc keeps the freed heap of a closed tab's frames, fields and analyses
            # (RSS that only ever grows to the peak); hand its free pages back.
            malloc_trim()

    def session_list(self) -> list[Session]:
        with self._lock:
            return list(self.sessions.values())

    def stop(self, timeout: float = 3.0) -> None:
        """Stop every session, then the server."""
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
        for s in sessions:
            s.stop(timeout)
        if self.server is not None:
            self.server.stop()
            self.server = None


def serve(
    scenario: str | None,
    host: str = "127.0.0.1",
    port: int = 8080,
    allow_origins: tuple[str, ...] = (),
    workdir: str | Path = DEFAULT_WORKDIR,
) -> int:
    """Serve the sandbox until Ctrl-C or SIGTERM; the CLI's ``serve`` command.

    Returns 0 after a clean stop, 2 when ``scenario`` cannot be loaded.
    """
    if scenario is not None:
        path = resolve_scenario(scenario)
        try:
            load(path)
        except LoadError as e:
            for fault in e.faults:
                print(f"{path}: {fault}", file=sys.stderr)
            return 2
    app = SandboxApp(scenario, host=host, port=port, allow_origins=allow_origins, workdir=workdir)
    try:
        app.start()
    except OSError as e:
        print(f"error: cannot serve on {host}:{port}: {e}", file=sys.stderr)
        return 2
    done = threading.Event()
    previous: dict[signal.Signals, object] = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda *_: done.set())
    if not is_loopback(host):
        print(
            f"warning: --host {host} serves the sandbox to other machines on the network; "
            "anyone who can reach it can drive it (use 127.0.0.1 for this machine only)",
            file=sys.stderr,
            flush=True,
        )
        for url in app.urls:
            print(f"  reachable at {url}", flush=True)
    print(f"Reactive Control Sandbox: {app.url}  (Ctrl-C to stop)", flush=True)
    try:
        while not done.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        print("stopping…", file=sys.stderr, flush=True)
        app.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]
    return 0
