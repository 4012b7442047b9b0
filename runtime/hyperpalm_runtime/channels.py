"""Thread-safe channels between bus callbacks and a service's tick: latest-value and FIFO."""

from __future__ import annotations

import threading
from collections import deque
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
