"""The server trusts nothing it receives (issue #15, item 4).

- :class:`OriginPolicy`: every HTTP request must name the bound address in its
  ``Host`` header (DNS rebinding), and a websocket upgrade that carries an
  ``Origin`` must come from the page's own origin (cross-site websocket
  hijacking), unless that origin was allowed with ``--allow-origin``.  Refusals
  are ``403`` responses, before any upgrade.
- :func:`install_frame_guard`: a websocket frame that does not decode to a viser
  message is counted (per connection and in :data:`FRAMES`) and dropped; the
  connection is closed after :data:`MAX_MALFORMED` of them.  Nothing is logged
  per frame.
- :class:`OnceLog`: an exception in one session's handler is logged once per
  session and place, as one line naming the session.

- :func:`install_gui_guard`: every GUI update a client sends is checked by
  :func:`sandbox.session.inputs.value_refusal` before viser applies it.
"""

from __future__ import annotations

import contextlib
import http
import ipaddress
import socket
import sys
import threading
import traceback
import weakref
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlsplit

from viser import _messages

from sandbox.session.inputs import value_refusal

__all__ = [
    "FRAMES",
    "MAX_MALFORMED",
    "FrameCounts",
    "OnceLog",
    "OriginPolicy",
    "guarded_serve",
    "install_frame_guard",
    "is_loopback",
    "quiet_loop_errors",
    "reachable_hosts",
]

#: Malformed frames tolerated from one connection before it is closed.
MAX_MALFORMED = 100


class OnceLog:
    """Logs each place's errors of one session (or of the server) once.

    Owned by what it logs for, so its memory of what was logged goes with it (a
    process-wide set would grow with every session ever opened).
    """

    def __init__(self, session: str) -> None:
        self.session = session
        self._seen: set[str] = set()
        self._lock = threading.Lock()

    def __call__(self, where: str, message: str) -> bool:
        """Print ``message``'s last line once per ``where``; True if printed."""
        with self._lock:
            if where in self._seen:
                return False
            self._seen.add(where)
        lines = message.strip().splitlines() or ["error"]
        print(f"[{self.session}] error in {where}: {lines[-1]}", file=sys.stderr, flush=True)
        return True


def is_loopback(host: str) -> bool:
    if host in ("localhost", ""):
        return host == "localhost"
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def reachable_hosts(host: str) -> list[str]:
    """Addresses a server bound to ``host`` answers on (all interfaces for a wildcard)."""
    if host not in ("0.0.0.0", "::", ""):
        return [host]
    found: list[str] = []
    with contextlib.suppress(OSError):
        for info in socket.getaddrinfo(socket.gethostname(), None):
            addr = str(info[4][0])
            if addr not in found and (":" not in addr or host == "::"):
                found.append(addr)
    # The address used for outgoing traffic (TEST-NET-1: nothing is sent).
    with contextlib.suppress(OSError), socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.connect(("192.0.2.1", 9))
        addr = str(s.getsockname()[0])
        if addr not in found:
            found.append(addr)
    return ["127.0.0.1", *[a for a in found if not is_loopback(a)]]


def _bracket(host: str) -> str:
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


@dataclass
class OriginPolicy:
    """Which ``Host`` and ``Origin`` headers the server accepts.

    Args:
        host: the address the server binds.
        allow_origins: extra origins (``scheme://host[:port]``) allowed to open
            the websocket, for deliberate embedding.
    """

    host: str
    allow_origins: tuple[str, ...] = ()
    refused: int = 0
    _names: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        names = [_bracket(h) for h in reachable_hosts(self.host)]
        if is_loopback(self.host) or self.host in ("0.0.0.0", "::", ""):
            names += ["localhost", "127.0.0.1", "[::1]"]
        with contextlib.suppress(OSError):
            if self.host in ("0.0.0.0", "::", ""):
                names.append(socket.gethostname())
        self._names = list(dict.fromkeys(n.lower() for n in names))
        self.allow_origins = tuple(o.rstrip("/").lower() for o in self.allow_origins)

    def hosts(self, port: int) -> set[str]:
        """Every acceptable ``Host`` header value for a server on ``port``."""
        out = {f"{n}:{port}" for n in self._names}
        if port == 80:
            out |= set(self._names)
        return out

    def check(self, headers: Any, port: int, upgrade: bool) -> str | None:
        """Why a request is refused, or ``None`` to let it through."""
        host = str(headers.get("Host", "")).strip().lower()
        if host not in self.hosts(port):
            return f"Host {host or '(none)'!r} is not this server's address"
        if not upgrade:
            return None
        origin = headers.get("Origin")
        if origin is None:
            return None  # not a browser: no page can be driving it
        origin = str(origin).strip().rstrip("/").lower()
        if origin in self.allow_origins:
            return None
        parts = urlsplit(origin)
        if parts.scheme in ("http", "https") and parts.netloc == host:
            return None
        return f"Origin {origin!r} is not this page's origin"

    def wrap(self, inner: Callable[..., Any] | None) -> Callable[..., Any]:
        """A websockets ``process_request`` that applies the policy before ``inner``."""

        def process_request(connection: Any, request: Any) -> Any:
            port = int(connection.local_address[1])
            upgrade = str(request.headers.get("Upgrade", "")).lower() == "websocket"
            why = self.check(request.headers, port, upgrade)
            if why is not None:
                self.refused += 1
                return connection.respond(http.HTTPStatus.FORBIDDEN, f"Refused: {why}.\n")
            return None if inner is None else inner(connection, request)

        return process_request


_PATCH_LOCK = threading.Lock()


@contextlib.contextmanager
def guarded_serve(policy: OriginPolicy) -> Iterator[None]:
    """Within this block, websocket servers viser starts apply ``policy``.

    viser builds its ``websockets`` server inside ``ViserServer(...)`` and offers
    no hook for the handshake; wrapping ``websockets.asyncio.server.serve`` for
    the duration of that call composes the policy with viser's own HTTP handler.
    """
    import websockets.asyncio.server as wss

    with _PATCH_LOCK:
        original = wss.serve

        def serve(*args: Any, **kwargs: Any) -> Any:
            kwargs["process_request"] = policy.wrap(kwargs.get("process_request"))
            return original(*args, **kwargs)

        wss.serve = serve  # type: ignore[assignment,misc]
        try:
            yield
        finally:
            wss.serve = original  # type: ignore[misc]


@dataclass
class FrameCounts:
    """Incoming frames: decoded, malformed (dropped), connections closed for abuse."""

    good: int = 0
    malformed: int = 0
    closed: int = 0
    by_connection: weakref.WeakKeyDictionary[Any, int] = field(
        default_factory=weakref.WeakKeyDictionary
    )

    def malformed_from(self, connection: Any) -> int:
        return self.by_connection.get(connection, 0)


#: Process-wide counts (every sandbox server of the process).
FRAMES = FrameCounts()
_installed = False


def install_frame_guard() -> None:
    """Replace viser's websocket consumer with one that counts and drops bad frames."""
    global _installed
    from viser.infra import _infra

    with _PATCH_LOCK:
        if _installed:
            return
        _installed = True

    async def consumer(
        websocket: Any, handle_message: Callable[[Any], None], message_class: Any
    ) -> None:
        while True:
            raw = await websocket.recv()
            try:
                if not isinstance(raw, bytes):
                    raise TypeError("text frame")
                message = message_class.deserialize(raw)
            except Exception:
                FRAMES.malformed += 1
                n = FRAMES.by_connection.get(websocket, 0) + 1
                FRAMES.by_connection[websocket] = n
                if n >= MAX_MALFORMED:
                    FRAMES.closed += 1
                    await websocket.close(1008, "too many malformed frames")
                    return
                continue
            FRAMES.good += 1
            handle_message(message)

    _infra._message_consumer = consumer  # type: ignore[assignment]


def quiet_loop_errors(loop: Any) -> None:
    """Log exceptions of tasks on viser's event loop as one line each, once per kind."""

    log_once = OnceLog("server")

    def handler(loop: Any, context: dict[str, Any]) -> None:
        exc = context.get("exception")
        what = type(exc).__name__ if exc is not None else "error"
        text = f"{what}: {exc}" if exc is not None else str(context.get("message"))
        log_once(f"event loop ({what})", text)

    loop.set_exception_handler(handler)


def install_gui_guard(
    client: Any, on_refuse: Callable[[str], object], on_error: Callable[[str], object]
) -> bool:
    """Check every GUI update ``client`` sends before viser applies it
    (:func:`sandbox.session.inputs.value_refusal`).

    ``on_refuse(message)`` is called for a refused value (the widget is sent the
    value in force again), ``on_error(traceback)`` if checking itself fails.
    Returns False when viser's internals are not where expected.
    """
    conn = client._websock_connection
    handlers = getattr(conn, "_incoming_handlers", {}).get(_messages.GuiUpdateMessage)
    gui = client.gui
    lookup = getattr(gui, "_gui_input_handle_from_uuid", None)
    if not handlers or lookup is None:
        return False
    inner = [h for h in handlers if getattr(h, "__self__", None) is gui]
    if not inner:
        return False
    original = inner[0]

    async def guarded(client_id: Any, message: Any) -> None:
        try:
            handle = lookup.get(message.uuid)
            updates = message.updates if isinstance(message.updates, dict) else None
            if handle is None:
                return
            why = "malformed update" if updates is None else None
            for prop, value in (updates or {}).items():
                why = why or value_refusal(handle, str(prop), value)
            if why is not None:
                on_refuse(why)
                conn.queue_message(
                    _messages.GuiUpdateMessage(message.uuid, {"value": handle.value})
                )
                return
        except Exception:
            on_error(traceback.format_exc())
            return
        await original(client_id, message)

    handlers[handlers.index(original)] = guarded
    return True
