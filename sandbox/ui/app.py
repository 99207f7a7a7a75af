"""``reactive-sandbox serve``: the viser server and its per-tab sessions.

Every browser tab (viser client) gets its own :class:`~sandbox.ui.session.Session`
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

from sandbox.ui.loader import LoadError, catalog, default_path, load
from sandbox.ui.session import Session

__all__ = ["SandboxApp", "serve"]


class SandboxApp:
    """The server and its sessions.

    Args:
        scenario: the scenario each new tab opens (``None``: the catalog default).
        host, port: where to bind; the bound port is :attr:`port` after :meth:`start`.
        fps: frame rate each session aims for.
    """

    def __init__(
        self,
        scenario: str | Path | None = None,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        fps: float = 60.0,
    ) -> None:
        self.scenario = Path(scenario) if scenario is not None else None
        self.host = host
        self.requested_port = port
        self.fps = fps
        self.server: viser.ViserServer | None = None
        self.sessions: dict[int, Session] = {}
        self._lock = threading.Lock()

    @property
    def port(self) -> int:
        assert self.server is not None, "not started"
        return self.server.get_port()

    @property
    def url(self) -> str:
        host = "127.0.0.1" if self.host in ("0.0.0.0", "", "::", "localhost") else self.host
        if ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{self.port}"

    def start(self) -> SandboxApp:
        """Start serving (returns at once; the server runs on viser's threads)."""
        with contextlib.redirect_stdout(io.StringIO()):  # viser prints its own banner
            server = viser.ViserServer(
                host=self.host, port=self.requested_port, label="Reactive Control Sandbox",
                verbose=False,
            )  # fmt: skip
        # A tab that closed mid-frame: its last messages are dropped, not an error.
        warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection")
        server.gui.configure_theme(show_share_button=False)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)
        self.server = server
        return self

    def _connect(self, client: viser.ClientHandle) -> None:
        initial = self.scenario or default_path()
        session = Session(client, catalog(self.scenario), initial, fps=self.fps)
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


def serve(scenario: str | None, host: str = "127.0.0.1", port: int = 8080) -> int:
    """Serve the sandbox until Ctrl-C or SIGTERM; the CLI's ``serve`` command.

    Returns 0 after a clean stop, 2 when ``scenario`` cannot be loaded.
    """
    if scenario is not None:
        path = Path(scenario)
        try:
            load(path)
        except LoadError as e:
            for fault in e.faults:
                print(f"{path}: {fault}", file=sys.stderr)
            return 2
    app = SandboxApp(scenario, host=host, port=port)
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
