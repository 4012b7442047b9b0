"""What the pipeline benchmark hears on the bus: a few header fields per message, kept small.

Only the msgpack header of each payload is read (no validation, no arrays), so a 1 MB colour
frame costs the listener one copy and a dict lookup.
"""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

from hyperpalm_runtime.bus import Bus
from hyperpalm_schemas import DecodeError, keys
from hyperpalm_schemas.codec import _unpack


@dataclass(frozen=True)
class Seen:
    """One message: when the bench received it and what its header says."""

    recv_ns: int
    stamp_ns: int
    origin_ns: int
    seq: int
    frame_seq: int = -1
    processing_ms: float = 0.0


@dataclass(frozen=True)
class HealthSample:
    """The fields of one Health message the report uses."""

    recv_ns: int
    cpu_s: float
    late_p50_ms: float
    late_p99_ms: float
    tick_hz: float
    ticks: int
    tick_p99_ms: float
    detail: str


@dataclass(frozen=True)
class ModeChange:
    """One transition of the modes state machine (a ModeState with a new ``transitions``)."""

    recv_ns: int
    phase: str
    reason: str


@dataclass(frozen=True)
class PoseSeen:
    """What one HandPose says of itself: whether it is a pose, and why it may not drive."""

    origin_ns: int
    valid: bool
    has_depth: bool
    note: str


@dataclass
class Recording:
    """Everything heard, per topic name (``keys.X.name``) and per service for health, the
    modes state machine's transitions, and what each hand pose says of itself."""

    seen: dict[str, list[Seen]] = field(default_factory=lambda: defaultdict(list))
    health: dict[str, list[HealthSample]] = field(default_factory=lambda: defaultdict(list))
    mode_changes: list[ModeChange] = field(default_factory=list)
    poses: list[PoseSeen] = field(default_factory=list)
    undecodable: int = 0


UNHEARD = frozenset({keys.DEPTH.name, keys.ROBOT_CAMERA.name})
"""Large payloads no figure uses: receiving them would only load the machine under test."""


class Collector:
    """Subscribes to every key of one robot but ``UNHEARD`` and records headers until
    ``close()``."""

    def __init__(self, bus: Bus) -> None:
        self.bus = bus
        self.recording = Recording()
        self.recording_on = False
        self._lock = threading.Lock()
        self._topics: dict[str, str | None] = {}
        self._heard: set[str] = set()
        self._transitions = -1
        for topic in keys.TOPICS:
            if topic.name not in UNHEARD:
                bus.subscribe_raw(topic.pattern(bus.robot), self._on_raw)

    def start(self) -> None:
        """Begin recording (after warm-up); messages before this only show liveness."""
        with self._lock:
            self.recording = Recording()
            self.recording_on = True

    def stop(self) -> Recording:
        with self._lock:
            self.recording_on = False
            return self.recording

    def _topic(self, key: str) -> str | None:
        name = self._topics.get(key, "")
        if name == "":
            topic = keys.topic_for_key(self.bus.robot, key)
            name = self._topics[key] = topic.name if topic is not None else None
        return name

    def _on_raw(self, key: str, payload: bytes) -> None:
        recv_ns = time.time_ns()
        name = self._topic(key)
        if name is None:
            return
        try:
            head, _ = _unpack(payload)
            body: dict[str, Any] = head["d"]
            h = body["header"]
        except (DecodeError, KeyError, TypeError):
            with self._lock:
                self.recording.undecodable += 1
            return
        with self._lock:
            rec = self.recording
            self._heard.add(name)
            if not self.recording_on:
                return
            if name == keys.HEALTH.name:
                rec.health[str(body.get("service", "?"))].append(
                    HealthSample(
                        recv_ns=recv_ns,
                        cpu_s=float(body.get("cpu_s", 0.0)),
                        late_p50_ms=float(body.get("late_p50_ms", 0.0)),
                        late_p99_ms=float(body.get("late_p99_ms", 0.0)),
                        tick_hz=float(body.get("tick_hz", 0.0)),
                        ticks=int(body.get("ticks", 0)),
                        tick_p99_ms=float(body.get("tick_p99_ms", 0.0)),
                        detail=str(body.get("detail", "")),
                    )
                )
                return
            if name == keys.MODE_STATE.name:
                self._mode_state(rec, recv_ns, body)
            elif name == keys.HAND_POSE.name:
                rec.poses.append(
                    PoseSeen(
                        origin_ns=int(h.get("origin_stamp_ns", 0)),
                        valid=bool(body.get("valid", False)),
                        has_depth=bool(body.get("has_depth", False)),
                        note=str(body.get("note", "")),
                    )
                )
            rec.seen[name].append(
                Seen(
                    recv_ns=recv_ns,
                    stamp_ns=int(h["stamp_ns"]),
                    origin_ns=int(h.get("origin_stamp_ns", 0)),
                    seq=int(h["seq"]),
                    frame_seq=int(body.get("frame_seq", -1)),
                    processing_ms=float(body.get("processing_ms", 0.0)),
                )
            )

    def _mode_state(self, rec: Recording, recv_ns: int, body: dict[str, Any]) -> None:
        """Keep a transition once (ModeState repeats periodically between them)."""
        transitions = int(body.get("transitions", 0))
        if transitions != self._transitions:
            self._transitions = transitions
            phase, reason = str(body.get("phase", "")), str(body.get("reason", ""))
            rec.mode_changes.append(ModeChange(recv_ns, phase, reason))

    def heard(self) -> set[str]:
        """Topic names heard at least once (recording or not)."""
        with self._lock:
            return set(self._heard)

    def close(self) -> None:
        self.bus.close()
