"""The Zenoh transport behind Bus, configured from RuntimeSettings."""

from __future__ import annotations

import contextlib
import json
import logging
import threading
import time
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

import zenoh

from hyperpalm_runtime.bus import Bus, QueryHandler, RawHandler
from hyperpalm_runtime.priority import adopt_callback_priority
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_schemas import DecodeError, Message, decode, encode, keys

M = TypeVar("M", bound=Message)
log = logging.getLogger("hyperpalm.zenoh")
DEFAULT_ROUTER = "tcp/127.0.0.1:7447"
RECONNECT_RETRY = {"period_init_ms": 200, "period_max_ms": 1000, "period_increase_factor": 1.5}
"""How often a lost link is dialled again. Zenoh's default backs off to 4 s; a robot that sits
safely while its link is down should be drivable again within about a second of the router's
return, and a loopback or LAN dial costs nothing."""


def zenoh_config(settings: RuntimeSettings) -> zenoh.Config:
    """A zenoh Config from settings: a file if given, then mode, endpoints and scouting."""
    conf = (
        zenoh.Config.from_file(str(settings.zenoh_config))
        if settings.zenoh_config
        else zenoh.Config()
    )
    # A config file (e.g. a secure-link file from `hyperpalm certs`) keeps its own mode and
    # scouting unless the settings name them explicitly.
    explicit = settings.model_fields_set
    if not settings.zenoh_config or "zenoh_mode" in explicit:
        conf.insert_json5("mode", json.dumps(settings.zenoh_mode))
    if not settings.zenoh_config or "zenoh_multicast" in explicit:
        conf.insert_json5("scouting/multicast/enabled", json.dumps(settings.zenoh_multicast))
    connect = settings.zenoh_connect
    if not connect and settings.zenoh_mode != "router" and not settings.zenoh_config:
        connect = [DEFAULT_ROUTER]
    listen = settings.zenoh_listen
    if not listen and settings.zenoh_mode == "peer" and not settings.zenoh_config:
        listen = ["tcp/127.0.0.1:0"]
    if connect:
        conf.insert_json5("connect/endpoints", json.dumps(connect))
    if not settings.zenoh_config:
        conf.insert_json5("connect/retry", json.dumps(RECONNECT_RETRY))
    if listen:
        conf.insert_json5("listen/endpoints", json.dumps(listen))
    return conf


LINK_WARN_AFTER_S = 2.0
"""A session still without any router or peer this long after opening says so (and keeps on
trying: zenoh re-dials per RECONNECT_RETRY)."""
OPEN_RETRY_S = 1.0
"""A client's open fails outright while no router answers; it is tried again this often."""


def connect_endpoints(conf: zenoh.Config) -> list[str]:
    try:
        value = json.loads(conf.get_json("connect/endpoints"))
    except (ValueError, TypeError):  # not set, or a per-mode table
        return []
    return [str(v) for v in value] if isinstance(value, list) else []


def open_session(settings: RuntimeSettings, stop: threading.Event | None = None) -> zenoh.Session:
    """A zenoh session from settings. A client, which zenoh will not open without a router,
    says once that it cannot reach one and tries again every OPEN_RETRY_S until ``stop``."""
    warned = False
    while True:
        conf = zenoh_config(settings)
        try:
            return zenoh.open(conf)
        except zenoh.ZError as exc:
            if "Unable to connect" not in str(exc) or (stop is not None and stop.is_set()):
                raise
            if not warned:
                log.warning(
                    "cannot reach a router at %s; retrying every %.0f s",
                    ", ".join(connect_endpoints(conf)) or "the configured endpoints",
                    OPEN_RETRY_S,
                )
                warned = True
        if stop is not None:
            if stop.wait(OPEN_RETRY_S):
                raise ConnectionError("stopped before a router was reached")
        else:
            time.sleep(OPEN_RETRY_S)


class LinkWatch:
    """Logs when a session has no router or peer within LINK_WARN_AFTER_S, loses its last one,
    or reaches one again; zenoh does the retrying."""

    def __init__(self, session: zenoh.Session, endpoints: list[str], period_s: float = 0.5):
        self.session, self.endpoints = session, endpoints
        self.connected: bool | None = None  # None: not yet known
        self.stop = threading.Event()
        self._period_s = period_s
        self._thread = threading.Thread(target=self._run, name="zenoh-link-watch", daemon=True)
        self._thread.start()

    def linked(self) -> bool:
        info = self.session.info
        return bool(list(info.routers_zid()) or list(info.peers_zid()))

    def _run(self) -> None:
        started = time.monotonic()
        where = ", ".join(self.endpoints)
        while not self.stop.wait(self._period_s):
            try:
                now = self.linked()
            except Exception:  # the session closed under us
                return
            if now and self.connected is not True:
                if self.connected is False:
                    log.info("reached the router at %s", where)
                self.connected = True
            elif not now and self.connected:
                log.warning("lost the link to %s; retrying", where)
                self.connected = False
            elif (
                not now
                and self.connected is None
                and time.monotonic() - started >= LINK_WARN_AFTER_S
            ):
                log.warning(
                    "cannot reach a router at %s after %.0f s; still trying "
                    "(is it running? `hyperpalm doctor` checks)",
                    where,
                    LINK_WARN_AFTER_S,
                )
                self.connected = False


def router_config(listen: list[str]) -> zenoh.Config:
    """A router listening on these endpoints, multicast scouting off."""
    conf = zenoh.Config()
    conf.insert_json5("mode", '"router"')
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("listen/endpoints", json.dumps(listen))
    conf.insert_json5("connect/retry", json.dumps(RECONNECT_RETRY))
    return conf


def _qos(robot: str, key: str) -> dict[str, Any]:
    """Events (e-stop, resets, safety and mode state) must not be dropped under congestion and
    overtake the frames; streams keep Zenoh's drop-when-congested, as a newer value follows."""
    topic = keys.topic_for_key(robot, key)
    if topic is not None and topic.kind == "event":
        return {
            "congestion_control": zenoh.CongestionControl.BLOCK,
            "priority": zenoh.Priority.INTERACTIVE_HIGH,
        }
    return {}


class ZenohBus(Bus):
    """A Bus on a real Zenoh session."""

    def __init__(self, settings: RuntimeSettings, session: zenoh.Session | None = None) -> None:
        super().__init__(settings.robot, settings.max_future_ms)
        self.session = session if session is not None else open_session(settings)
        self._owned = session is None
        endpoints = connect_endpoints(zenoh_config(settings)) if self._owned else []
        self._watch = LinkWatch(self.session, endpoints) if endpoints else None
        self._lock = threading.Lock()
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._entities: list[Any] = []
        self._closed = False

    def _publisher(self, key: str) -> zenoh.Publisher:
        pub = self._publishers.get(key)
        if pub is None:
            with self._lock:
                pub = self._publishers.get(key)
                if pub is None:
                    pub = self.session.declare_publisher(key, **_qos(self.robot, key))
                    self._publishers[key] = pub
        return pub

    def put_raw(self, key: str, payload: bytes) -> None:
        self._publisher(key).put(payload)

    def has_subscribers(self, key: str) -> bool:
        status: Any = self._publisher(key).matching_status  # the stub says bool; it is not
        return bool(status.matching)

    def subscribe_raw(self, pattern: str, handler: RawHandler) -> None:
        def callback(sample: zenoh.Sample) -> None:
            adopt_callback_priority()
            try:
                handler(str(sample.key_expr), sample.payload.to_bytes())
            except Exception as exc:  # a handler bug must not kill zenoh's thread
                self.note_malformed(str(sample.key_expr), exc)

        self._entities.append(self.session.declare_subscriber(pattern, callback))

    def declare_queryable(self, key: str, reply: Callable[[], Message]) -> None:
        def on_query(query: zenoh.Query) -> None:
            adopt_callback_priority()
            try:
                query.reply(key, encode(reply()))
            except Exception as exc:
                log.warning("queryable %s failed: %s", key, exc)

        self._entities.append(self.session.declare_queryable(key, on_query))

    def query(self, key: str, expected: type[M], timeout_s: float = 1.0) -> M | None:
        return self._first_good(key, self.session.get(key, timeout=timeout_s), expected)

    def _first_good(self, key: str, replies: Iterable[zenoh.Reply], expected: type[M]) -> M | None:
        """The first reply that decodes as ``expected``; malformed ones are counted."""
        for reply in replies:
            if reply.ok is None:
                continue
            try:
                return decode(reply.ok.payload.to_bytes(), expected)
            except DecodeError as exc:
                self.note_malformed(key, exc)
        return None

    def serve(self, key: str, handler: QueryHandler) -> None:
        def on_query(query: zenoh.Query) -> None:
            adopt_callback_priority()
            payload = query.payload.to_bytes() if query.payload is not None else None
            answered = threading.Event()

            def reply(message: Message) -> None:
                if answered.is_set():
                    return
                answered.set()
                try:
                    query.reply(query.key_expr, encode(message))
                    query.drop()  # the reply is final: the asker need not wait for its timeout
                except Exception as exc:  # the asker gave up, or the session closed
                    log.debug("queryable %s: late reply failed: %s", key, exc)

            try:
                handler(payload, reply)
            except Exception as exc:
                log.warning("queryable %s failed: %s", key, exc)

        self._entities.append(self.session.declare_queryable(key, on_query))

    def ask(
        self, key: str, request: Message | None, expected: type[M], timeout_s: float = 1.0
    ) -> M | None:
        """Waits (within ``timeout_s``) for a queryable to match first: a query sent right
        after the session opened would otherwise find no route yet and come back empty."""
        payload = encode(request) if request is not None else None
        deadline = time.monotonic() + timeout_s
        querier = self.session.declare_querier(key, timeout=timeout_s)
        try:
            status: Any = querier.matching_status  # the stub says bool; it is not
            while not status.matching and time.monotonic() < deadline:
                time.sleep(0.01)
                status = querier.matching_status
            if not status.matching:
                return None
            return self._first_good(key, querier.get(payload=payload), expected)
        finally:
            with contextlib.suppress(Exception):
                querier.undeclare()

    def declare_token(self, key: str) -> None:
        self._entities.append(self.session.liveliness().declare_token(key))

    def alive(self, pattern: str) -> set[str]:
        return {
            str(r.ok.key_expr)
            for r in self.session.liveliness().get(pattern, timeout=0.5)
            if r.ok is not None
        }

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._watch is not None:
            self._watch.stop.set()
        for entity in self._entities + list(self._publishers.values()):
            with contextlib.suppress(Exception):  # already gone with the session
                entity.undeclare()
        self._entities.clear()
        self._publishers.clear()
        if self._owned:
            self.session.close()
