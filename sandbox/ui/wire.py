"""What one tab's websocket carries: bytes and frames, counted where they are sent.

viser serialises a window of queued messages into one websocket frame (msgpack,
zstd, raw binary buffers) and hands it to ``ServerConnection.send``.
:func:`meter_client` wraps that method on the client's own connection, so
:class:`WireMeter` counts exactly the bytes that leave the server for that tab;
the session reads it to report bytes per published frame and per field update
(``python -m benchmarks.browser``).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import viser

__all__ = ["WireMeter", "WireSnapshot", "meter_client"]


@dataclass(frozen=True)
class WireSnapshot:
    """Totals at one instant: bytes and websocket frames sent, frames received."""

    sent_bytes: int
    sent_frames: int
    received_frames: int

    def __sub__(self, other: WireSnapshot) -> WireSnapshot:
        return WireSnapshot(
            self.sent_bytes - other.sent_bytes,
            self.sent_frames - other.sent_frames,
            self.received_frames - other.received_frames,
        )


class WireMeter:
    """Counters of one connection (updated on viser's event-loop thread)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.sent_bytes = 0
        self.sent_frames = 0
        self.received_frames = 0
        self.largest = 0

    def count_sent(self, n: int) -> None:
        with self._lock:
            self.sent_bytes += n
            self.sent_frames += 1
            self.largest = max(self.largest, n)

    def count_received(self) -> None:
        with self._lock:
            self.received_frames += 1

    def snapshot(self) -> WireSnapshot:
        with self._lock:
            return WireSnapshot(self.sent_bytes, self.sent_frames, self.received_frames)


def _connection(server: viser.ViserServer, client: viser.ClientHandle) -> Any | None:
    """The websockets ``ServerConnection`` behind ``client`` (``None`` if it is gone)."""
    ws = getattr(server, "_websock_server", None)
    live = getattr(ws, "_live_connections", None)
    return None if live is None else live.get(client.client_id)


def meter_client(server: viser.ViserServer, client: viser.ClientHandle) -> WireMeter:
    """A meter of everything sent to ``client`` from now on.

    Falls back to an idle meter when viser's internals are not where expected
    (a newer viser): the sandbox works, the benchmark then reports zero bytes.
    """
    meter = WireMeter()
    conn = _connection(server, client)
    if conn is None:
        return meter
    send = conn.send

    async def counted_send(message: Any, *args: Any, **kwargs: Any) -> None:
        size = len(message) if isinstance(message, (bytes, bytearray, memoryview, str)) else 0
        meter.count_sent(size)
        await send(message, *args, **kwargs)

    conn.send = counted_send
    return meter
