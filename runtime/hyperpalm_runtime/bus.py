"""Typed publish/subscribe over Zenoh, and an in-memory bus with the same behaviour for tests.

Callbacks never block: they decode, validate and push into a channel. Anything that fails
to decode is counted, logged at most once per second per key, and dropped; so is a message
stamped further in the future than ``max_future_ms`` (a forged stamp, or a sender's clock
ahead of ours), which would otherwise outrank every honest message after it.
"""

from __future__ import annotations

import abc
import logging
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

from hyperpalm_runtime.channels import Fifo, Latest, LatestBySource
from hyperpalm_schemas import DecodeError, Message, decode, encode, now_ns
from hyperpalm_schemas.keys import Topic

M = TypeVar("M", bound=Message)
RawHandler = Callable[[str, bytes], None]
QueryHandler = Callable[[bytes | None, Callable[[Any], None]], None]
"""A queryable's handler: the query's payload (None if it had none) and a ``reply(message)``
that may be called later, from another thread (once)."""
log = logging.getLogger("hyperpalm.bus")
MAX_FUTURE_MS = 200.0
"""Default bound on how far ahead of this machine's clock a message may be stamped."""


class Bus(abc.ABC):
    """What a service sees of the network: typed topics for one robot."""

    def __init__(self, robot: str, max_future_ms: float = MAX_FUTURE_MS) -> None:
        self.robot = robot
        self.wake = threading.Event()
        self.max_future_ns = int(max_future_ms * 1e6)
        self.malformed = 0
        self.future = 0
        """Messages dropped for a stamp too far ahead of this clock (counted in malformed too)."""
        self.published = 0
        self._last_warn: dict[str, float] = {}

    # --- typed API -------------------------------------------------------------------
    def publish(self, topic: Topic[M], message: M, **params: str) -> None:
        """Send ``message`` on ``topic``; the type checker ties the message type to the key."""
        self.put_raw(topic.key(self.robot, **params), encode(message))
        self.published += 1

    def latest(self, topic: Topic[M], wake: bool = True) -> Latest[M]:
        """Subscribe, keeping only the newest message (frames, commands, poses)."""
        chan: Latest[M] = Latest(self.wake if wake else None)
        self._subscribe_typed(topic, chan.push)
        return chan

    def latest_by_source(
        self,
        topic: Topic[M],
        source_of: Callable[[M], str] | None = None,
        max_sources: int = 8,
        wake: bool = True,
    ) -> LatestBySource[M]:
        """Subscribe, keeping the newest message of each sender (``header.source`` by default),
        so that no sender can starve another by flooding the key."""
        chan: LatestBySource[M] = LatestBySource(
            source_of or (lambda m: m.header.source), max_sources, self.wake if wake else None
        )
        self._subscribe_typed(topic, chan.push)
        return chan

    def events(self, topic: Topic[M], maxlen: int = 256, wake: bool = True) -> Fifo[M]:
        """Subscribe, keeping every message in order (e-stop, mode changes)."""
        chan: Fifo[M] = Fifo(maxlen, self.wake if wake else None)
        self._subscribe_typed(topic, chan.push)
        return chan

    def _subscribe_typed(self, topic: Topic[M], push: Callable[[M], None]) -> None:
        def on_raw(key: str, payload: bytes) -> None:
            try:
                msg = decode(payload, topic.message)
            except DecodeError as exc:
                self.note_malformed(key, exc)
                return
            ahead = msg.header.stamp_ns - now_ns()
            if self.max_future_ns > 0 and ahead > self.max_future_ns:
                self.future += 1
                self.note_malformed(key, DecodeError(f"stamped {ahead / 1e6:.0f} ms in the future"))
                return
            push(msg)

        self.subscribe_raw(topic.pattern(self.robot), on_raw)

    def note_malformed(self, key: str, exc: Exception) -> None:
        self.malformed += 1
        now = time.monotonic()
        if now - self._last_warn.get(key, -1e9) >= 1.0:
            self._last_warn[key] = now
            log.warning(
                "dropped malformed message on %s (%d so far): %.200s", key, self.malformed, exc
            )

    # --- transport -------------------------------------------------------------------
    @abc.abstractmethod
    def put_raw(self, key: str, payload: bytes) -> None: ...

    @abc.abstractmethod
    def subscribe_raw(self, pattern: str, handler: RawHandler) -> None: ...

    @abc.abstractmethod
    def has_subscribers(self, key: str) -> bool:
        """Whether any subscriber anywhere matches ``key`` (so a put now would be delivered)."""

    @abc.abstractmethod
    def declare_queryable(self, key: str, reply: Callable[[], Message]) -> None: ...

    @abc.abstractmethod
    def query(self, key: str, expected: type[M], timeout_s: float = 1.0) -> M | None: ...

    @abc.abstractmethod
    def serve(self, key: str, handler: QueryHandler) -> None:
        """A queryable that reads the query's payload and may answer after returning."""

    @abc.abstractmethod
    def ask(
        self, key: str, request: Message | None, expected: type[M], timeout_s: float = 1.0
    ) -> M | None:
        """Query ``key`` with ``request`` as the payload; the first valid reply, or None."""

    @abc.abstractmethod
    def declare_token(self, key: str) -> None: ...

    @abc.abstractmethod
    def alive(self, pattern: str) -> set[str]:
        """Keys of the liveliness tokens now alive under ``pattern``."""

    @abc.abstractmethod
    def close(self) -> None: ...

    def __enter__(self) -> Bus:
        return self

    def __exit__(self, *_exc: Any) -> None:
        self.close()


class MemoryBus(Bus):
    """An in-process bus: delivery is synchronous inside ``put_raw``, through the real codec.

    Several services may share one MemoryBus; ``sent`` keeps every (key, payload) for tests.
    """

    def __init__(self, robot: str = "hp1", max_future_ms: float = MAX_FUTURE_MS) -> None:
        super().__init__(robot, max_future_ms)
        self._subs: list[tuple[str, RawHandler]] = []
        self._queryables: dict[str, Callable[[], Message]] = {}
        self._handlers: dict[str, QueryHandler] = {}
        self._tokens: set[str] = set()
        self.sent: list[tuple[str, bytes]] = []

    def put_raw(self, key: str, payload: bytes) -> None:
        self.sent.append((key, payload))
        for pattern, handler in list(self._subs):
            if key_matches(pattern, key):
                handler(key, payload)

    def subscribe_raw(self, pattern: str, handler: RawHandler) -> None:
        self._subs.append((pattern, handler))

    def has_subscribers(self, key: str) -> bool:
        return any(key_matches(pattern, key) for pattern, _ in self._subs)

    def declare_queryable(self, key: str, reply: Callable[[], Message]) -> None:
        self._queryables[key] = reply

    def query(self, key: str, expected: type[M], timeout_s: float = 1.0) -> M | None:
        reply = self._queryables.get(key)
        if reply is None:
            return None
        return decode(encode(reply()), expected)

    def serve(self, key: str, handler: QueryHandler) -> None:
        self._handlers[key] = handler

    def ask(
        self, key: str, request: Message | None, expected: type[M], timeout_s: float = 1.0
    ) -> M | None:
        """Answered when the handler replies within ``timeout_s`` (a deferred reply needs
        another thread, such as a ServiceRunner, to get there)."""
        handler = self._handlers.get(key)
        if handler is None:
            return None
        got: list[bytes] = []
        done = threading.Event()

        def reply(message: Message) -> None:
            got.append(encode(message))
            done.set()

        handler(encode(request) if request is not None else None, reply)
        if not done.wait(timeout_s):
            return None
        return decode(got[0], expected)

    def declare_token(self, key: str) -> None:
        self._tokens.add(key)

    def alive(self, pattern: str) -> set[str]:
        return {k for k in self._tokens if key_matches(pattern, k)}

    def close(self) -> None:
        self._subs.clear()

    def messages(self, topic: Topic[M]) -> list[M]:
        """Every message sent so far on ``topic`` (any params), decoded."""
        pattern = topic.pattern(self.robot)
        return [decode(p, topic.message) for k, p in self.sent if key_matches(pattern, k)]


def key_matches(pattern: str, key: str) -> bool:
    """Zenoh key-expression matching for concrete keys: ``*`` is one chunk, ``**`` any."""
    p, k = pattern.split("/"), key.split("/")

    def match(i: int, j: int) -> bool:
        if i == len(p):
            return j == len(k)
        if p[i] == "**":
            return any(match(i + 1, jj) for jj in range(j, len(k) + 1))
        if j == len(k):
            return False
        return (p[i] == "*" or p[i] == k[j]) and match(i + 1, j + 1)

    return match(0, 0)
