"""Thread-safe channels between bus callbacks and a service's tick: latest-value (one slot, or
one per sender) and FIFO."""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from typing import Generic, TypeVar

T = TypeVar("T")


class Latest(Generic[T]):
    """A ring channel of one: a new value replaces the old, so no backlog can build."""

    def __init__(self, wake: threading.Event | None = None) -> None:
        self._lock = threading.Lock()
        self._value: T | None = None
        self._fresh = False
        self._wake = wake
        self.received = 0
        self.overwritten = 0

    def push(self, value: T) -> None:
        with self._lock:
            if self._fresh:
                self.overwritten += 1
            self._value = value
            self._fresh = True
            self.received += 1
        if self._wake is not None:
            self._wake.set()

    def take(self) -> T | None:
        """The newest value if it has not been taken yet, else None."""
        with self._lock:
            if not self._fresh:
                return None
            self._fresh = False
            return self._value

    def waiting(self) -> T | None:
        """The newest value if it has not been taken yet, without taking it."""
        with self._lock:
            return self._value if self._fresh else None

    def peek(self) -> T | None:
        """The newest value, taken or not."""
        with self._lock:
            return self._value


class Fifo(Generic[T]):
    """A bounded FIFO for events; when full the oldest is dropped and counted."""

    def __init__(self, maxlen: int = 256, wake: threading.Event | None = None) -> None:
        self._lock = threading.Lock()
        self._items: deque[T] = deque()
        self._maxlen = maxlen
        self._wake = wake
        self.received = 0
        self.dropped = 0

    def push(self, value: T) -> None:
        with self._lock:
            if len(self._items) >= self._maxlen:
                self._items.popleft()
                self.dropped += 1
            self._items.append(value)
            self.received += 1
        if self._wake is not None:
            self._wake.set()

    def drain(self) -> list[T]:
        with self._lock:
            items = list(self._items)
            self._items.clear()
            return items

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)


class LatestBySource(Generic[T]):
    """A latest-value slot per sender, so a sender that floods the key cannot overwrite, and so
    starve, another's messages. At most ``max_sources`` slots: a new sender evicts the one that
    was heard from longest ago, never a pinned one (e.g. the lease holder)."""

    def __init__(
        self,
        source_of: Callable[[T], str],
        max_sources: int = 8,
        wake: threading.Event | None = None,
    ) -> None:
        self._lock = threading.Lock()
        self._source_of = source_of
        self._slots: dict[str, tuple[T, bool]] = {}
        """Source -> (newest value, not yet taken); insertion order is least recently heard."""
        self._pinned = ""
        self._max = max(2, max_sources)
        self._wake = wake
        self.received = 0
        self.overwritten = 0
        self.evicted = 0

    def push(self, value: T) -> None:
        source = self._source_of(value)
        with self._lock:
            old = self._slots.pop(source, None)
            if old is not None and old[1]:
                self.overwritten += 1
            elif old is None and len(self._slots) >= self._max:
                victim = next(s for s in self._slots if s != self._pinned)
                del self._slots[victim]
                self.evicted += 1
            self._slots[source] = (value, True)
            self.received += 1
        if self._wake is not None:
            self._wake.set()

    def pin(self, source: str) -> None:
        """Never evict ``source`` ('' pins none)."""
        with self._lock:
            self._pinned = source

    def take_all(self) -> dict[str, T]:
        """Every sender's newest value not taken yet."""
        with self._lock:
            fresh = {s: v for s, (v, new) in self._slots.items() if new}
            for s in fresh:
                self._slots[s] = (fresh[s], False)
            return fresh

    def waiting(self) -> list[T]:
        """The values not taken yet, without taking them."""
        with self._lock:
            return [v for v, new in self._slots.values() if new]
