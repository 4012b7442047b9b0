"""The page's server: static files and one WebSocket, on an asyncio loop in its own thread.

The service thread posts the newest state (JSON text) and camera frames (binary, see
``pack_frame``) with ``post``; each browser gets only the newest of each, so a slow client
skips frames instead of building a backlog. Commands from the page (e-stop, reset) go to
``on_command`` (which must not block) and are answered with an ack.

Checked, in this order: every request's Host against the allow-list (before any file or
socket), a WebSocket's Origin against its Host, and, for every command but an e-stop, that
the connection has shown the token of a page this server served (its ``hello``).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import struct
import threading
import time
from collections.abc import Callable, Iterable
from importlib import resources
from typing import Any
from urllib.parse import urlsplit

from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from hyperpalm_console.access import PageTokens, allow_list, host_allowed

log = logging.getLogger("hyperpalm.console.server")
logging.getLogger("websockets.server").setLevel(logging.WARNING)  # not a line per request
Payload = str | bytes
CommandHandler = Callable[[dict[str, Any]], dict[str, Any]]
WS_PATH = "/ws"
PAGE_PATHS = ("/", "/index.html")
TOKEN_SLOT = b'<meta name="hp-token" content="">'
"""Where index.html gets its page token."""
TOKEN_FREE = frozenset({"estop"})
"""Commands accepted without a page token. A stop must never be refused: not for a missing or
stale token (a page left open across a console restart), not for anything else. Every other
command, including any added later, needs the token."""
_TYPES = {
    "html": "text/html; charset=utf-8",
    "js": "text/javascript; charset=utf-8",
    "css": "text/css; charset=utf-8",
    "svg": "image/svg+xml",
    "png": "image/png",
}


def static_files() -> dict[str, tuple[str, bytes]]:
    """Every bundled front-end file by URL path: (content type, bytes). Nothing is fetched."""
    root = resources.files("hyperpalm_console") / "static"
    files: dict[str, tuple[str, bytes]] = {}
    for entry in root.iterdir():
        ext = entry.name.rsplit(".", 1)[-1]
        if entry.is_file() and ext in _TYPES:
            files["/" + entry.name] = (_TYPES[ext], entry.read_bytes())
    files["/"] = files["/index.html"]
    return files


class _Client:
    def __init__(self, ws: ServerConnection) -> None:
        self.ws = ws
        self.has_token = False  # showed the token of a page this server served
        self.dirty: set[str] = set()
        self.wake = asyncio.Event()


class ConsoleServer:
    """Serves the page on ``host:port`` until ``stop()``; ``port`` 0 picks a free one."""

    def __init__(
        self, host: str, port: int, on_command: CommandHandler, allowed_hosts: Iterable[str] = ()
    ) -> None:
        self.host = host
        self.port = port
        self.on_command = on_command
        self.allowed_hosts = allow_list(allowed_hosts, host)
        self.files = static_files()
        if self.files["/index.html"][1].count(TOKEN_SLOT) != 1:
            raise RuntimeError("index.html has no hp-token meta slot: its buttons would not work")
        self.tokens = PageTokens()
        self._refusal_logged = 0.0
        self.loop = asyncio.new_event_loop()
        self._latest: dict[str, Payload] = {}
        self._clients: set[_Client] = set()
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._stop: asyncio.Future[None] | None = None
        self._thread = threading.Thread(target=self._run, name="console-server", daemon=True)

    @property
    def clients(self) -> int:
        return len(self._clients)

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def start(self, timeout_s: float = 5.0) -> None:
        self._thread.start()
        if not self._ready.wait(timeout_s):
            raise RuntimeError("console server did not start")
        if self._error is not None:
            raise self._error

    def stop(self) -> None:
        if self._thread.is_alive():
            self.loop.call_soon_threadsafe(self._finish)
            self._thread.join(timeout=5.0)

    def post(self, kind: str, payload: Payload) -> None:
        """Thread-safe: make ``payload`` the newest ``kind`` and wake every client."""
        if not self.loop.is_closed():
            with contextlib.suppress(RuntimeError):  # loop closing under us at shutdown
                self.loop.call_soon_threadsafe(self._set, kind, payload)

    # --- loop side -----------------------------------------------------------------------
    def _run(self) -> None:
        asyncio.set_event_loop(self.loop)
        try:
            self.loop.run_until_complete(self._main())
        except BaseException as exc:
            self._error = exc
            self._ready.set()
        finally:
            self.loop.close()

    async def _main(self) -> None:
        self._stop = self.loop.create_future()
        async with serve(
            self._session,
            self.host,
            self.port,
            process_request=self._http,
            max_size=1 << 16,
            compression=None,  # JPEG does not compress; deflate would only cost CPU
        ) as server:
            self.port = next(iter(server.sockets)).getsockname()[1]
            self._ready.set()
            await self._stop

    def _finish(self) -> None:
        if self._stop is not None and not self._stop.done():
            self._stop.set_result(None)

    def _set(self, kind: str, payload: Payload) -> None:
        self._latest[kind] = payload
        for client in self._clients:
            client.dirty.add(kind)
            client.wake.set()

    def _http(self, conn: ServerConnection, request: Request) -> Response | None:
        if not host_allowed(request.headers.get_all("Host"), self.allowed_hosts, self.port):
            if time.monotonic() - self._refusal_logged >= 1.0:  # a hostile page can flood
                self._refusal_logged = time.monotonic()
                log.warning("refused a request for Host %.80r", request.headers.get_all("Host"))
            return _response(403, "text/plain", b"Host not allowed (see allowed_hosts)")
        path = urlsplit(request.path).path
        if path == WS_PATH:
            if not _same_origin(request.headers):
                return _response(403, "text/plain", b"cross-origin WebSocket refused")
            return None  # go on with the WebSocket handshake
        if path in PAGE_PATHS:
            ctype, page = self.files["/index.html"]
            meta = f'<meta name="hp-token" content="{self.tokens.issue()}">'
            return _response(200, ctype, page.replace(TOKEN_SLOT, meta.encode()))
        found = self.files.get(path)
        if found is None:
            return _response(404, "text/plain", b"not found")
        return _response(200, *found)

    async def _session(self, ws: ServerConnection) -> None:
        client = _Client(ws)
        client.dirty.update(self._latest)
        client.wake.set()
        self._clients.add(client)
        sender = asyncio.create_task(self._send_loop(client))
        try:
            async for raw in ws:
                await ws.send(json.dumps(await self._command(client, raw)))
        except ConnectionClosed:
            pass
        finally:
            self._clients.discard(client)
            sender.cancel()

    async def _send_loop(self, client: _Client) -> None:
        with contextlib.suppress(ConnectionClosed, asyncio.CancelledError):
            while True:
                await client.wake.wait()
                client.wake.clear()
                kinds, client.dirty = client.dirty, set()
                for kind in sorted(kinds, key=lambda k: k != "state"):  # state first
                    await client.ws.send(self._latest[kind])

    async def _command(self, client: _Client, raw: Payload) -> dict[str, Any]:
        try:
            cmd = json.loads(raw)
            if not isinstance(cmd, dict):
                raise ValueError("a command is a JSON object")
        except ValueError as exc:
            return {"type": "ack", "ok": False, "error": f"bad command: {exc}"}
        kind = cmd.get("type")
        ack = {"type": "ack", "command": kind, "id": cmd.get("id")}
        if kind == "hello":
            client.has_token = self.tokens.valid(cmd.get("token"))
            if client.has_token:
                return {**ack, "ok": True}
            return {**ack, "ok": False, "error": "unknown page token: reload the page"}
        if not client.has_token and not (isinstance(kind, str) and kind in TOKEN_FREE):
            log.warning("refused %.40r from a connection without a page token", kind)
            return {**ack, "ok": False, "error": f"{kind} refused: no page token (reload the page)"}
        try:
            # Called on the loop itself: a Zenoh put only queues (~0.1 ms), and an e-stop
            # should not wait for a worker thread to be scheduled on a busy machine.
            reply = self.on_command(cmd)
        except Exception as exc:
            log.exception("command %r failed", cmd.get("type"))
            reply = {"ok": False, "error": str(exc)}
        return {**ack, **reply}


def pack_frame(tag: bytes, meta: dict[str, Any], jpeg: bytes) -> bytes:
    """A binary frame message: tag byte, u32 LE length of the JSON metadata, JSON, JPEG."""
    head = json.dumps(meta, separators=(",", ":")).encode()
    return tag + struct.pack("<I", len(head)) + head + jpeg


def _same_origin(headers: Headers) -> bool:
    """Refuse WebSockets opened by pages of other origins (a reset must come from this page)."""
    origin = headers.get("Origin")
    if origin is None:
        return True  # not a browser
    return urlsplit(origin).netloc == headers.get("Host", "")


def _response(status: int, content_type: str, body: bytes) -> Response:
    reasons = {200: "OK", 403: "Forbidden", 404: "Not Found"}
    headers = Headers(
        [
            ("Content-Type", content_type),
            ("Content-Length", str(len(body))),
            ("Cache-Control", "no-store"),  # a page token must not outlive its page
            # Framed by another site, the page would keep its token and take clicks meant
            # for that site (a RESET and its "Yes, reset"): never inside a frame.
            ("X-Frame-Options", "DENY"),
            ("Content-Security-Policy", "frame-ancestors 'none'"),
            ("Connection", "close"),
        ]
    )
    return Response(status, reasons[status], headers, body)
