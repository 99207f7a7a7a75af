"""The sandbox served from Python without blocking: a handle for scripts and notebooks.

:func:`start_server` starts a :class:`~sandbox.ui.app.SandboxApp` on viser's threads
and returns a :class:`ServerHandle`.  In Jupyter the handle shows the live scene in
the cell, in an IFrame (``_repr_html_``), as meshcat's visualiser does.
"""

from __future__ import annotations

import html
import socket
from pathlib import Path
from types import TracebackType

from sandbox.ui.app import SandboxApp

__all__ = ["ServerHandle", "start_server"]


class ServerHandle:
    """A running server: its :attr:`url`, :meth:`stop`, and a live view in Jupyter.

    Also a context manager: ``with sandbox.serve() as s: ...`` stops it on exit.
    """

    def __init__(self, app: SandboxApp, *, height: int = 600) -> None:
        self.app = app
        self.height = height
        self._url = app.url  # the server forgets its port once stopped
        self._stopped = False

    @property
    def url(self) -> str:
        """The page's address (loopback first)."""
        return self._url

    @property
    def running(self) -> bool:
        return not self._stopped

    def stop(self) -> None:
        """Stop every session and the server (again is a no-op)."""
        if not self._stopped:
            self._stopped = True
            self.app.stop()

    def __enter__(self) -> ServerHandle:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    def __repr__(self) -> str:
        state = "running" if self.running else "stopped"
        return f"<ServerHandle {self.url} ({state})>"

    def _repr_html_(self) -> str:
        if not self.running:
            return f"<p>The sandbox at {html.escape(self.url)} is stopped.</p>"
        url = html.escape(self.url, quote=True)
        return (
            f'<iframe src="{url}" style="width: 100%; height: {int(self.height)}px; '
            'border: none;" allow="fullscreen"></iframe>'
            f'<p><a href="{url}" target="_blank">{html.escape(self.url)}</a></p>'
        )


def _free_port(host: str) -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def start_server(
    scenario: str | Path | None = None, *, host: str = "127.0.0.1", port: int = 0
) -> ServerHandle:
    """Start serving ``scenario`` on ``host:port`` (``port = 0``: a free one) and
    return at once.

    Raises:
        ScenarioError: ``scenario`` names no file nor built-in scenario.
        OSError: the address cannot be bound.
    """
    app = SandboxApp(scenario, host=host, port=port or _free_port(host))
    app.start()
    return ServerHandle(app)
