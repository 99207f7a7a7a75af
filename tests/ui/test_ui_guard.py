"""The server trusts nothing it receives (issue #15 item 4), at the protocol level.

A raw HTTP client crafts websocket upgrades with foreign ``Origin``/``Host``
headers; a websocket client speaking viser's protocol sends values no widget
would send (``"nan×"``, an unknown option, a string for a number, NaN) and frames
that are not messages at all.  No browser needed.
"""

from __future__ import annotations

import gc
import math
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import msgspec
import numpy as np
import pytest
import viser
from websockets.sync.client import connect

from sandbox.session import commands as c
from sandbox.session.inputs import gain_refusal
from sandbox.ui.app import SandboxApp
from sandbox.ui.guard import FRAMES, OriginPolicy
from sandbox.ui.tab import Session
from sandbox.ui.wire import WireSnapshot
from tests.browser_util import free_port, wait_for

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.filterwarnings("ignore:Queued a")


@pytest.fixture(scope="module")
def app() -> Iterator[SandboxApp]:
    a = SandboxApp(str(ROOT / "scenarios" / "round_obstacle.json"), port=free_port()).start()
    yield a
    a.stop()


def upgrade(port: int, host: str, origin: str | None) -> str:
    """The status line the server answers a websocket upgrade with."""
    lines = [
        "GET / HTTP/1.1",
        f"Host: {host}",
        "Upgrade: websocket",
        "Connection: Upgrade",
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
        "Sec-WebSocket-Version: 13",
        f"Sec-WebSocket-Protocol: viser-v{viser.__version__}",
    ]
    if origin is not None:
        lines.append(f"Origin: {origin}")
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        return s.recv(4096).decode("latin-1").split("\r\n", 1)[0]


def test_cross_origin_upgrades_are_refused_and_same_origin_accepted(app: SandboxApp):
    port = app.port
    own = f"127.0.0.1:{port}"
    assert " 101 " in upgrade(port, own, f"http://{own}")
    assert " 101 " in upgrade(port, f"localhost:{port}", f"http://localhost:{port}")
    assert " 403 " in upgrade(port, own, "http://evil.example")
    assert " 403 " in upgrade(port, own, f"http://evil.example:{port}")
    # DNS rebinding: the attacker's name resolves here, so Origin matches Host.
    assert " 403 " in upgrade(port, f"evil.example:{port}", f"http://evil.example:{port}")
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:  # the page too
        s.sendall(f"GET / HTTP/1.1\r\nHost: evil.example:{port}\r\n\r\n".encode())
        assert " 403 " in s.recv(4096).decode("latin-1").split("\r\n", 1)[0]


def test_allow_origin_admits_an_embedding_page():
    a = SandboxApp(None, port=free_port(), allow_origins=("https://embed.example",)).start()
    try:
        own = f"127.0.0.1:{a.port}"
        assert " 101 " in upgrade(a.port, own, "https://embed.example")
        assert " 403 " in upgrade(a.port, own, "https://other.example")
    finally:
        a.stop()


def test_policy_knows_the_bound_address():
    p = OriginPolicy("127.0.0.1")
    assert (
        p.check({"Host": "127.0.0.1:8080", "Origin": "http://127.0.0.1:8080"}, 8080, True) is None
    )
    assert "Host" in (p.check({"Host": "127.0.0.1:9999"}, 8080, False) or "")
    assert "Origin" in (p.check({"Host": "localhost:8080", "Origin": "null"}, 8080, True) or "")


class Client:
    """viser's wire protocol, as a hostile client would speak it."""

    def __init__(self, app: SandboxApp) -> None:
        before = {id(s) for s in app.session_list()}
        self.ws = connect(
            f"ws://127.0.0.1:{app.port}",
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            origin=f"http://127.0.0.1:{app.port}",  # type: ignore[arg-type]
            max_size=None,
        )
        self.send(
            "ViewerCameraMessage", wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, 0.0, 10.0), fov=1.0,
            near=0.01, far=100.0, image_height=600, image_width=800, look_at=(0.0, 0.0, 0.0),
            up_direction=(0.0, 0.0, 1.0),
        )  # fmt: skip
        self.session: Session = wait_for(
            lambda: next((s for s in app.session_list() if id(s) not in before), None),
            what="a session",
        )
        wait_for(lambda: self.session.panel is not None and self.session.frames > 2, what="panel")

    def send(self, kind: str, **fields: object) -> None:
        self.ws.send(msgspec.msgpack.encode({"type": kind, **fields}))

    def set_value(self, handle: object, value: object) -> None:
        self.send("GuiUpdateMessage", uuid=handle._impl.uuid, updates={"value": value})  # type: ignore[attr-defined]

    def close(self) -> None:
        self.ws.close()


def notices(session: Session) -> str:
    return " | ".join(f"{n.title}: {n.body}" for n in session.state.notices)


def test_a_hostile_client_leaves_its_session_playable(app: SandboxApp, capfd):
    cl = Client(app)
    s = cl.session
    try:
        panel = s.panel
        assert panel is not None
        seen: list[str] = []
        real_notify = s.state.notify
        s.state.notify = lambda n: (seen.append(f"{n.title}: {n.body}"), real_notify(n))  # type: ignore[method-assign]
        malformed0 = FRAMES.malformed
        cl.set_value(panel.speed, "nan×")
        cl.set_value(panel.speed, "abc×")
        cl.set_value(panel.scenario, "../../etc/passwd")
        cl.set_value(panel.controller, "no-such-controller")
        k1 = panel._gains.handles[0]  # type: ignore[union-attr]
        cl.set_value(k1, "abc")  # a string where a number belongs
        cl.set_value(k1, math.nan)
        cl.set_value(k1, True)
        cl.send("GuiUpdateMessage", uuid=k1._impl.uuid, updates="not a dict")
        cl.ws.send(b"\x00\x01 not msgpack")
        cl.ws.send("a text frame")
        cl.ws.send(msgspec.msgpack.encode({"type": "NoSuchMessage"}))
        cl.ws.send(msgspec.msgpack.encode([1, 2, 3]))
        wait_for(lambda: FRAMES.malformed >= malformed0 + 4, what="malformed frames counted")
        wait_for(lambda: len(seen) >= 7, what="refusals")
        text = " | ".join(seen)
        assert "nan×" in text and "abc×" in text and "not one of its options" in text
        assert "expected a number" in text and "not a finite number" in text
        state = s.state
        assert state.speed == 1.0 and state.controller_kind() == "pfm"
        assert state.loaded is not None and state.loaded.path.name == "round_obstacle.json"
        assert state.setup.robots[0].controller_params.k1 == 1.0
        assert panel.speed.value == "1×" and isinstance(k1.value, float) and k1.value == 1.0
        # Still playable, over the same connection.
        s.put(c.Play())
        wait_for(lambda: s.state.sim.t > 0.3, what="the session to play")
        assert s.alive and not s.errors
    finally:
        cl.close()
    err = capfd.readouterr().err
    assert "Traceback" not in err, err


def test_an_error_in_one_session_is_logged_once_with_its_session(app: SandboxApp, capfd):
    a, b = Client(app), Client(app)
    try:
        real = a.session.state.apply

        def broken(command: c.Command) -> None:
            if isinstance(command, c.ResetView):
                raise RuntimeError("boom in a handler")
            real(command)

        a.session.state.apply = broken  # type: ignore[method-assign]
        for k in range(1, 4):  # one at a time: a frame stops at its first failing command
            a.session.put(c.ResetView())
            wait_for(lambda k=k: len(a.session.errors) >= k, what=f"error {k}")
        a.session.put(c.Play())
        b.session.put(c.Play())
        wait_for(lambda: a.session.state.sim.t > 0.2 and b.session.state.sim.t > 0.2, what="both")
        assert not b.session.errors
    finally:
        a.close()
        b.close()
    err = capfd.readouterr().err
    lines = [ln for ln in err.splitlines() if "boom in a handler" in ln]
    assert len(lines) == 1 and a.session.name in lines[0], err
    assert "Traceback" not in err


def test_gain_refusals_name_the_gain_bounds_and_meaning():
    from sandbox.core.controllers import CONTROLLERS

    p = CONTROLLERS["switching"].params()
    why = gain_refusal(p, "k1", -5.0)
    assert why is not None and "k1" in why and "(0, 100]" in why and "Pa" in why
    assert "http" not in why
    assert gain_refusal(p, "k1", 50.0) is None
    assert "(0, 100]" in (gain_refusal(p, "k1", 500.0) or "")
    assert "finite" in (gain_refusal(p, "k1", float("inf")) or "")
    assert "must exceed" in (gain_refusal(p, "xi", 0.5) or "")  # a cross-gain rule
    assert "number" in (gain_refusal(p, "k1", "2.5") or "")


def test_non_loopback_host_warns_and_prints_reachable_urls():
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandbox", "serve", "--host", "0.0.0.0", "--port", str(port)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        out = []
        deadline = time.time() + 60
        assert proc.stdout is not None
        while time.time() < deadline:
            line = proc.stdout.readline()
            out.append(line)
            if "Ctrl-C" in line or not line:
                break
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    text = "".join(out)
    assert "warning" in err and "0.0.0.0" in err, err
    assert "reachable at http://127.0.0.1:" in text, text
    assert "Traceback" not in err


def test_levels_are_one_node_each_and_publish_only_what_changed(app: SandboxApp):
    cl = Client(app)
    s = cl.session
    try:
        field = s.field
        assert field is not None
        wait_for(lambda: field.grid is not None and field._curves.get("composite"), what="curves")
        assert s.analysis is not None
        wait_for(lambda: s.analysis.result is not None, timeout=60, what="the analysis")
        nodes = field._curves["composite"]
        assert len(nodes) >= 5 and all(n.colors.shape == (3,) for n in nodes.values())
        # Paused and untouched: nothing is sent but the heartbeat (~190 B a beat).
        assert s._heartbeat is not None
        w0 = on_the_wire(s)  # the first analysis drawn and sent
        b0 = s._heartbeat._n
        idle = on_the_wire(s, beats=3) - w0
        beats = s._heartbeat._n - b0
        assert idle.sent_frames <= beats + 1, (idle, beats)
        assert idle.sent_bytes < 300 * (beats + 1), (idle, beats)
        # A field update sends the level sets once per field (coarse while the edit
        # settles, then full), far under the old ~0.5 MB.
        assert field.grid is not None
        gen, columns, result = field.generation, len(field.grid.x), s.analysis.result
        w0 = s.meter.snapshot()
        s.put(c.MoveObstacle(0, (11.0, 9.0)))
        wait_for(
            lambda: (
                field.generation > gen
                and field.grid is not None
                and len(field.grid.x) == columns
                and s.analysis is not None
                and s.analysis.result is not result
            ),
            what="the full-resolution field and the analysis of the moved obstacle",
        )
        sent = (on_the_wire(s) - w0).sent_bytes
        assert 1_000 < sent < 60_000, sent
        assert np.allclose(s.state.setup.world.obstacles[0].shape.reference, [11.0, 9.0])
    finally:
        cl.close()


def on_the_wire(s: Session, beats: int = 1) -> WireSnapshot:
    """The tab's wire meter once ``beats`` more heartbeats have been published and a
    websocket frame has gone out after them.

    A tab's messages leave in the order they were queued, so everything the session
    published before those heartbeats has been sent by then (a condition, not a
    pause); the window holds ``beats`` or ``beats + 1`` heartbeats.
    """
    heartbeat = s._heartbeat
    assert heartbeat is not None
    target = heartbeat._n + beats
    wait_for(lambda: heartbeat._n >= target, what=f"{beats} heartbeats")
    frames = s.meter.snapshot().sent_frames

    def after() -> WireSnapshot | None:
        snap = s.meter.snapshot()
        return snap if snap.sent_frames > frames else None

    return wait_for(after, what="a websocket frame after the heartbeats")


def live(kind: type) -> int:
    gc.collect()
    return sum(isinstance(o, kind) for o in gc.get_objects())


def test_closed_protocol_sessions_are_freed(app: SandboxApp):
    """Sessions opened and closed leave nothing behind: Session and viser ClientHandle
    objects, their scene-node handles and threads all return to their counts before
    (counted with gc, not by memory size)."""
    from viser._scene_handles import SceneNodeHandle

    def session_threads() -> list[str]:
        return [t.name for t in threading.enumerate() if t.name.startswith("session-")]

    wait_for(lambda: not app.session_list() and not session_threads(), what="earlier sessions")
    before = (live(Session), live(viser.ClientHandle), live(SceneNodeHandle))

    def threads() -> set[str]:  # viser's thread pool grows to its bound, then stays
        return {
            t.name for t in threading.enumerate() if not t.name.startswith("ThreadPoolExecutor")
        }

    threads0 = threads()
    for _ in range(2):
        open_play_close(app, 2)
    after = (live(Session), live(viser.ClientHandle), live(SceneNodeHandle))
    # An earlier test's session may still be collected meanwhile: never more than before.
    assert all(a <= b for a, b in zip(after, before, strict=True)), (after, before)
    assert threads() <= threads0


def open_play_close(app: SandboxApp, n: int) -> None:
    """``n`` protocol tabs that play (one sent ``"nan×"``), closed; waits for their
    sessions and threads to end."""
    clients = [Client(app) for _ in range(n)]
    for cl in clients:
        cl.session.put(c.Play())
        cl.set_value(cl.session.panel.speed, "nan×")  # type: ignore[union-attr]
    wait_for(lambda: all(cl.session.state.sim.t > 0.1 for cl in clients), what="play")
    names = {cl.session.name for cl in clients}
    for cl in clients:
        cl.close()
    wait_for(lambda: not app.session_list(), what="the closed tabs' sessions to end")
    wait_for(
        lambda: not [t for t in threading.enumerate() for n in names if t.name.startswith(n)],
        what="the sessions' threads to end",
    )


@pytest.mark.parametrize(
    "gains, path",
    [({"D": 1e-200}, "robots[0].controller.D"), ({"k1": 1e-12, "k2": 1e-12}, "controller.k2")],
)
def test_unusable_gains_tell_the_analysis_panel_why(tmp_path: Path, gains, path):
    """D = 1e-200 or k1 = k2 = 1e-12: the tab's analysis reports the gain at fault
    (shown as "Analysis failed: …") instead of silently showing no stationary points."""
    import json

    from sandbox.session.loader import load
    from sandbox.ui.analysisview import analysis_job

    doc = json.loads((ROOT / "scenarios" / "round_obstacle.json").read_text())
    doc["robots"][0]["controller"].update(gains)
    (tmp_path / "s.json").write_text(json.dumps(doc))
    setup = load(tmp_path / "s.json").setup
    result = analysis_job(setup, 0)()
    assert result.error is not None and path in result.error, result.error
    assert "cannot be analysed" in result.error and result.doc == {}
