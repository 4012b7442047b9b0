"""The page's server on loopback: static files, the WebSocket feed and commands (no browser)."""

from __future__ import annotations

import base64
import json
import os
import re
import socket
import struct
import urllib.error
import urllib.request
from collections.abc import Iterator
from typing import Any

import pytest
from websockets.sync.client import connect
from websockets.typing import Origin

from hyperpalm_console.service import ConsoleService
from hyperpalm_console.settings import ConsoleSettings
from hyperpalm_console.testing import frame_messages
from hyperpalm_runtime import MemoryBus
from hyperpalm_schemas import keys

T0 = 1_700_000_000 * 10**9  # a fixed past instant: the bus drops messages stamped ahead of now


Console = tuple[MemoryBus, ConsoleService]


@pytest.fixture
def console() -> Iterator[Console]:
    bus = MemoryBus("hp1")
    svc = ConsoleService(bus, ConsoleSettings(port=0), serve=True)
    try:
        yield bus, svc
    finally:
        svc.close()


def get(url: str) -> tuple[int, str, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=5) as r:
            return r.status, r.headers["Content-Type"], r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers["Content-Type"], e.read()


def raw_request(port: int, path: str, headers: dict[str, str]) -> tuple[int, bytes]:
    """Send one hand-written HTTP/1.1 request (any Host) and return its status and body."""
    lines = [f"GET {path} HTTP/1.1", *(f"{k}: {v}" for k, v in headers.items()), "", ""]
    with socket.create_connection(("127.0.0.1", port), timeout=5) as sock:
        sock.sendall("\r\n".join(lines).encode())
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = sock.recv(4096)
            if not chunk:
                break
            data += chunk
        head, _, body = data.partition(b"\r\n\r\n")
        length = re.search(rb"(?i)content-length: *(\d+)", head)
        while length and len(body) < int(length[1]):
            chunk = sock.recv(65536)
            if not chunk:
                break
            body += chunk
    return int(head.split(b" ", 2)[1]), body


def upgrade_headers(host: str, origin: str) -> dict[str, str]:
    return {
        "Host": host,
        "Origin": origin,
        "Upgrade": "websocket",
        "Connection": "Upgrade",
        "Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode(),
        "Sec-WebSocket-Version": "13",
    }


def page_token(url: str) -> str:
    m = re.search(rb'<meta name="hp-token" content="([A-Za-z0-9_-]+)">', get(url)[2])
    assert m is not None, "no token in the page"
    return m[1].decode()


def command(ws: Any, cmd: dict[str, Any]) -> dict[str, Any]:
    """Send one command and return its ack (state and frames in between are skipped)."""
    ws.send(json.dumps(cmd))
    while True:
        m = ws.recv(timeout=5)
        if isinstance(m, str) and json.loads(m)["type"] == "ack":
            ack: dict[str, Any] = json.loads(m)
            return ack


def test_serves_the_bundled_page_and_nothing_else(console: Console) -> None:
    _bus, svc = console
    status, ctype, body = get(svc.url)
    assert status == 200 and ctype.startswith("text/html") and b"E-STOP" in body
    status, ctype, body = get(svc.url + "app.js")
    assert status == 200 and "javascript" in ctype and b"WebSocket" in body
    assert get(svc.url + "../pyproject.toml")[0] == 404
    assert get(svc.url + "nothing.js")[0] == 404


def test_page_references_only_its_own_files(console: Console) -> None:
    _bus, svc = console
    html = get(svc.url)[2].decode() + get(svc.url + "app.js")[2].decode()
    assert "http://" not in html and "https://" not in html  # no CDN: works offline


def test_websocket_streams_state_and_frames_and_takes_an_estop(console: Console) -> None:
    bus, svc = console
    for topic, msg, params in frame_messages(0, T0):
        bus.publish(topic, msg, **params)
    svc.tick(T0 + 50_000_000)
    with connect(svc.url.replace("http", "ws") + "ws") as ws:
        got: dict[str, Any] = {}
        while len(got) < 3:
            m = ws.recv(timeout=5)
            if isinstance(m, str):
                got["state"] = json.loads(m)
            else:
                (n,) = struct.unpack_from("<I", m, 1)
                got[chr(m[0])] = (json.loads(m[5 : 5 + n]), m[5 + n :])
        state = got["state"]
        assert isinstance(state, dict) and state["values"]["gesture"]["label"] == "Open"
        hand_meta, hand_jpeg = got["H"]
        robot_meta, robot_jpeg = got["R"]
        assert hand_jpeg[:2] == b"\xff\xd8" and robot_jpeg[:2] == b"\xff\xd8"  # JPEG SOI
        assert hand_meta["seq"] == 0 and hand_meta["overlay"]["exact"] is True
        assert len(hand_meta["overlay"]["points_px"]) == 21
        assert robot_meta["width"] == 320 and "overlay" not in robot_meta
        ws.send(json.dumps({"type": "estop", "id": 7}))
        while True:
            m = ws.recv(timeout=5)
            if isinstance(m, str) and json.loads(m)["type"] == "ack":
                ack = json.loads(m)
                break
    assert ack == {"type": "ack", "command": "estop", "id": 7, "ok": True}
    assert len(bus.messages(keys.ESTOP)) == 1


def test_a_cross_origin_page_cannot_open_the_websocket(console: Console) -> None:
    _bus, svc = console
    with pytest.raises(Exception, match="403"):
        connect(svc.url.replace("http", "ws") + "ws", origin=Origin("http://evil.example"))


def test_a_rebound_host_is_refused_before_any_file(console: Console) -> None:
    """DNS rebinding: evil.example re-pointed at 127.0.0.1, so Host and Origin agree."""
    _bus, svc = console
    assert svc.server is not None
    port = svc.server.port
    for host in ("evil.example", f"evil.example:{port}"):
        for path in ("/", "/app.js"):
            status, body = raw_request(port, path, {"Host": host, "Origin": f"http://{host}"})
            assert status == 403 and b"E-STOP" not in body and b"hp-token" not in body
    assert raw_request(port, "/", {"Host": f"localhost:{port}"})[0] == 200


def test_a_rebound_host_cannot_open_the_websocket(console: Console) -> None:
    _bus, svc = console
    assert svc.server is not None
    port = svc.server.port
    evil = f"evil.example:{port}"
    assert raw_request(port, "/ws", upgrade_headers(evil, f"http://{evil}"))[0] == 403
    assert svc.server.clients == 0
    # The same handshake by this server's own name opens (the request above was well formed).
    ok = f"127.0.0.1:{port}"
    assert raw_request(port, "/ws", upgrade_headers(ok, f"http://{ok}"))[0] == 101


def test_each_page_gets_a_fresh_token_and_cannot_be_framed(console: Console) -> None:
    _bus, svc = console
    assert page_token(svc.url) != page_token(svc.url + "index.html")
    with urllib.request.urlopen(svc.url, timeout=5) as r:
        assert r.headers["X-Frame-Options"] == "DENY"
        assert r.headers["Cache-Control"] == "no-store"


def test_a_reset_needs_the_page_token_and_names_the_latch(console: Console) -> None:
    bus, svc = console
    with connect(svc.url.replace("http", "ws") + "ws") as ws:
        reset = {"type": "reset", "confirm": True, "latch_id": "L7"}
        ack = command(ws, reset)
        assert ack["ok"] is False and "token" in ack["error"]
        assert command(ws, {"type": "hello", "token": "guessed"})["ok"] is False
        assert command(ws, {"type": ["reset"]})["ok"] is False  # refused, connection kept
        assert command(ws, reset)["ok"] is False
        assert bus.messages(keys.ESTOP_RESET) == []
        assert command(ws, {"type": "hello", "token": page_token(svc.url)})["ok"] is True
        assert command(ws, {**reset, "id": 3}) == {
            "type": "ack", "command": "reset", "id": 3, "ok": True,
        }  # fmt: skip
    [msg] = bus.messages(keys.ESTOP_RESET)
    assert msg.latch_id == "L7" and msg.confirm is True


def test_an_estop_goes_out_without_a_token_or_with_a_stale_one(console: Console) -> None:
    bus, svc = console
    with connect(svc.url.replace("http", "ws") + "ws") as ws:
        assert command(ws, {"type": "estop", "reason": "no token"})["ok"] is True
        assert command(ws, {"type": "hello", "token": "from-an-earlier-run"})["ok"] is False
        assert command(ws, {"type": "estop", "reason": "stale token"})["ok"] is True
    assert [m.reason for m in bus.messages(keys.ESTOP)] == ["no token", "stale token"]
