"""``hyperpalm list / hz / bw``: what is on the bus, who sends it, how often and how much,
like ROS 2's ``topic list -v``, ``topic hz`` and ``topic bw``."""

from __future__ import annotations

import itertools
import math
import statistics
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from hyperpalm_schemas import MESSAGE_TYPES, DecodeError, decode, peek_type


@dataclass
class KeyStats:
    """Arrival times and sizes of one key's recent messages (a sliding window)."""

    window: int = 1000
    times_ns: deque[int] = field(default_factory=deque)
    sizes: deque[int] = field(default_factory=deque)
    type_name: str = "?"
    publishers: set[str] = field(default_factory=set)
    total: int = 0

    def add(self, now_ns: int, size: int) -> None:
        self.times_ns.append(now_ns)
        self.sizes.append(size)
        self.total += 1
        while len(self.times_ns) > self.window:
            self.times_ns.popleft()
            self.sizes.popleft()

    def rate_hz(self) -> float:
        """Messages per second over the window (0 with fewer than two)."""
        if len(self.times_ns) < 2:
            return 0.0
        span = self.times_ns[-1] - self.times_ns[0]
        return (len(self.times_ns) - 1) * 1e9 / span if span > 0 else math.inf

    def intervals_s(self) -> list[float]:
        t = list(self.times_ns)
        return [(b - a) / 1e9 for a, b in itertools.pairwise(t)]

    def bandwidth_bps(self) -> float:
        """Bytes per second over the window (the first message's bytes are not counted)."""
        if len(self.times_ns) < 2:
            return 0.0
        span = self.times_ns[-1] - self.times_ns[0]
        return sum(list(self.sizes)[1:]) * 1e9 / span if span > 0 else math.inf

    def hz_line(self) -> str:
        gaps = self.intervals_s()
        if not gaps:
            return "no new messages"
        sd = statistics.pstdev(gaps)
        return (
            f"average rate: {self.rate_hz():.3f}\n"
            f"\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s std dev: {sd:.5f}s "
            f"window: {len(self.times_ns)}"
        )

    def bw_line(self) -> str:
        if not self.sizes:
            return "no new messages"
        sizes = list(self.sizes)
        return (
            f"{human(self.bandwidth_bps())}/s from {len(sizes)} messages\n"
            f"\tMessage size mean: {human(statistics.fmean(sizes))} "
            f"min: {human(min(sizes))} max: {human(max(sizes))}"
        )


def human(n: float) -> str:
    for unit in ("B", "KB", "MB", "GB"):
        if abs(n) < 1000 or unit == "GB":
            return f"{n:.2f} {unit}"
        n /= 1000
    return f"{n:.2f} GB"


class Census:
    """Per-key stats from a raw subscriber callback; the message type and publisher (header
    source) are read from the first message of each key and then about once a second."""

    def __init__(self, clock: Callable[[], int], window: int = 1000) -> None:
        self._clock = clock
        self._window = window
        self._lock = threading.Lock()
        self._last_peek: dict[str, int] = {}
        self.keys: dict[str, KeyStats] = {}

    def on_message(self, key: str, payload: bytes) -> None:
        now = self._clock()
        with self._lock:
            stats = self.keys.setdefault(key, KeyStats(self._window))
            stats.add(now, len(payload))
            peek = now - self._last_peek.get(key, -(1 << 62)) >= 1_000_000_000
            if peek:
                self._last_peek[key] = now
        if peek:
            type_name, source = describe(payload)
            with self._lock:
                stats.type_name = type_name
                if source:
                    stats.publishers.add(source)

    def table(self) -> list[str]:
        """One line per key: key, type, publishers, rate, bandwidth."""
        with self._lock:
            rows = [
                (
                    k,
                    s.type_name,
                    ",".join(sorted(s.publishers)) or "?",
                    s.rate_hz(),
                    s.bandwidth_bps(),
                )
                for k, s in sorted(self.keys.items())
            ]
        if not rows:
            return ["no messages seen"]
        w = max(len(r[0]) for r in rows)
        head = f"{'KEY':<{w}}  {'TYPE':<14} {'PUBLISHER':<14} {'RATE':>9}  BANDWIDTH"
        return [head] + [
            f"{k:<{w}}  {t:<14} {p:<14} {hz:>7.1f}Hz  {human(bw)}/s" for k, t, p, hz, bw in rows
        ]


def describe(payload: bytes) -> tuple[str, str]:
    """The message type and its header's source ('' if it has none or does not decode)."""
    try:
        type_name = peek_type(payload)
    except DecodeError:
        return "malformed", ""
    model = MESSAGE_TYPES.get(type_name)
    if model is None:
        return type_name, ""
    try:
        return type_name, decode(payload, model).header.source
    except DecodeError:
        return type_name, ""
